//! The viewer page in a real browser: headless Chromium (Debian's package, /usr/bin/chromium) loads a
//! generated page with each renderer (WebGL, and the canvas-2D fallback that `#canvas2d` selects), dumps
//! the DOM its script built and takes a screenshot; the test asserts the renderer, the status line, the
//! evaluation badge, that the screenshot is not blank and that it shows the object's and the hand's
//! colours. Skipped where Chromium is not installed.

mod view_fixture;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use view_fixture::{
    arg, gagrasp, grasps, scratch, shades_of, write_grasps, write_object, write_report,
};

const CHROMIUM: &str = "/usr/bin/chromium";

/// Runs headless Chromium on `url` with `extra` arguments and a fresh profile `dir/profile-TAG`;
/// returns what it printed (kept in files: a dumped page outgrows a pipe's buffer). Killed after 60 s.
fn chromium(dir: &Path, tag: &str, url: &str, extra: &[String]) -> (String, String) {
    let (out_path, err_path) = (
        dir.join(format!("{tag}.out")),
        dir.join(format!("{tag}.err")),
    );
    let file = |p: &Path| std::fs::File::create(p).expect("log file");
    let mut child = Command::new(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--window-size=1000,700",
            "--virtual-time-budget=2000",
        ])
        .arg(format!(
            "--user-data-dir={}",
            dir.join(format!("profile-{tag}")).display()
        ))
        .args(extra)
        .arg(url)
        .stdout(Stdio::from(file(&out_path)))
        .stderr(Stdio::from(file(&err_path)))
        .spawn()
        .expect("chromium starts");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().ok();
            panic!("chromium did not finish within 60 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let read =
        |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    (read(&out_path), read(&err_path))
}

#[test]
fn chromium_shows_the_object_with_webgl_and_with_the_canvas_fallback() {
    if !Path::new(CHROMIUM).exists() {
        println!("skipped: {CHROMIUM} is not installed (apt-get install chromium)");
        return;
    }
    let dir = scratch("chromium");
    let object = write_object(&dir);
    let g = write_grasps(&dir, grasps(3), "test+box");
    let report = write_report(&dir, 3);
    let page = dir.join("page.html");
    let out = gagrasp(&[
        "view",
        "--grasps",
        &arg(&g),
        "--object",
        &arg(&object),
        "--report",
        &arg(&report),
        "--out",
        &arg(&page),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let url = format!("file://{}", page.display());

    for (tag, suffix) in [("webgl", ""), ("canvas2d", "#canvas2d")] {
        // one run dumps the page after its scripts ran and takes the screenshot
        let shot = dir.join(format!("{tag}.png"));
        let (dom, log) = chromium(
            &dir,
            tag,
            &format!("{url}{suffix}"),
            &[
                "--dump-dom".into(),
                format!("--screenshot={}", shot.display()),
            ],
        );
        assert!(
            dom.contains(&format!(r#"data-renderer="{tag}""#)),
            "{tag}: renderer not chosen: {}",
            &dom[..dom.len().min(400)]
        );
        assert!(
            dom.contains(&format!("{tag} · shadowhand · 3 grasps")),
            "{tag}: status line missing"
        );
        assert!(dom.contains("success"), "{tag}: evaluation badge missing");
        let bytes = std::fs::read(&shot)
            .unwrap_or_else(|_| panic!("{tag}: no screenshot; chromium said {log}"));
        let img = viz::Image::from_png(&bytes, &shot.display().to_string()).expect("decodes");
        assert_eq!((img.width(), img.height()), (1000, 700));
        let first = img.pixel(0, img.height() - 1);
        let differing = img.pixels().iter().filter(|p| **p != first).count();
        assert!(
            differing > 20_000,
            "{tag}: the page looks blank ({differing} pixels differ)"
        );
        let object = shades_of(&img, viz::OBJECT_COLOUR, 8.0);
        let hand = shades_of(&img, viz::HAND_COLOUR, 8.0);
        assert!(
            object > 2_000,
            "{tag}: {object} pixels of the object's colour"
        );
        assert!(hand > 2_000, "{tag}: {hand} pixels of the hand's colour");
    }
    std::fs::remove_dir_all(&dir).ok();
}
