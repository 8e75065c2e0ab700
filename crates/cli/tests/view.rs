//! `gagrasp view`: the page and the picture it writes, and its answers to bad input.

mod view_fixture;

use view_fixture::{
    arg, gagrasp, grasps, scratch, shades_of, write_grasps, write_object, write_report,
};

/// Asserts the run failed with exit code 1 and a message containing `needle`, and wrote nothing in `dir`
/// but the inputs `keep`.
fn assert_refused(out: &std::process::Output, needle: &str, dir: &std::path::Path, keep: &[&str]) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(needle), "expected {needle:?} in: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    for entry in std::fs::read_dir(dir).expect("dir") {
        let name = entry
            .expect("entry")
            .file_name()
            .to_string_lossy()
            .into_owned();
        assert!(keep.contains(&name.as_str()), "left {name} behind");
    }
}

/// `gagrasp view` of grasps `g` on `object` into the page `page`, nothing else asked.
fn view_page(
    g: &std::path::Path,
    object: &std::path::Path,
    page: &std::path::Path,
) -> std::process::Output {
    gagrasp(&[
        "view",
        "--grasps",
        &arg(g),
        "--object",
        &arg(object),
        "--out",
        &arg(page),
    ])
}

#[test]
fn writes_a_page_with_results_and_a_picture() {
    let dir = scratch("ok");
    let object = write_object(&dir);
    let g = write_grasps(&dir, grasps(4), "test+box");
    let report = write_report(&dir, 4);
    let (page, png) = (dir.join("page.html"), dir.join("grasp.png"));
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
        "--png",
        &arg(&png),
        "--index",
        "2",
        "--width",
        "320",
        "--height",
        "240",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("viewer: 4 grasps of test+box"), "{stdout}");
    let data = viz::read_viewer_data(&std::fs::read_to_string(&page).expect("page")).expect("data");
    assert_eq!(data.grasps.len(), 4);
    assert_eq!(data.object.triangles.len(), 12 * 3);
    let info: Vec<viz::GraspInfo> = data
        .grasps
        .iter()
        .map(|g| g.info.clone().expect("info"))
        .collect();
    assert_eq!(info[0].success, Some(true));
    assert_eq!(info[1].success, Some(false));
    assert_eq!(info[2].penetration_mm, Some(2.5));
    assert_eq!(info[2].contacts, Some(5));
    assert!(info[3]
        .error
        .as_deref()
        .is_some_and(|e| e.contains("far outside")));
    assert_eq!(info[3].contacts, None);
    let img =
        viz::Image::from_png(&std::fs::read(&png).expect("png"), "grasp.png").expect("decodes");
    assert_eq!((img.width(), img.height()), (320, 240));
    assert!(
        shades_of(&img, viz::OBJECT_COLOUR, 3.0) > 500,
        "object not visible"
    );
    assert!(
        shades_of(&img, viz::HAND_COLOUR, 3.0) > 500,
        "hand not visible"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_missing_grasp_file_is_named() {
    let dir = scratch("missing");
    let object = write_object(&dir);
    let page = dir.join("page.html");
    let out = gagrasp(&[
        "view",
        "--grasps",
        "/no/such/grasps.json",
        "--object",
        &arg(&object),
        "--out",
        &arg(&page),
    ]);
    assert_refused(
        &out,
        "/no/such/grasps.json: cannot read",
        &dir,
        &["box.stl"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_nan_grasp_is_refused_by_its_index() {
    let dir = scratch("nan");
    let object = write_object(&dir);
    let mut gs = grasps(3);
    gs[1][12] = f64::NAN;
    let g = write_grasps(&dir, gs, "test+box");
    // the JSON writer stores NaN as null; the reader reads it back as NaN
    let text = std::fs::read_to_string(&g).expect("grasps");
    assert!(text.contains("null"));
    let page = dir.join("page.html");
    let out = view_page(&g, &object, &page);
    assert_refused(
        &out,
        "grasp 1: grasp for shadowhand: non-finite value at index 12",
        &dir,
        &["box.stl", "grasps.json"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_unwritable_output_directory_is_refused_before_any_work() {
    let dir = scratch("unwritable");
    let object = write_object(&dir);
    let g = write_grasps(&dir, grasps(2), "test+box");
    let out = gagrasp(&[
        "view",
        "--grasps",
        &arg(&g),
        "--object",
        &arg(&object),
        "--out",
        "/nonexistent-dir/page.html",
    ]);
    assert_refused(
        &out,
        "cannot write /nonexistent-dir/page.html: directory /nonexistent-dir does not exist",
        &dir,
        &["box.stl", "grasps.json"],
    );
    // a bad --png directory stops the page too: nothing is half-written
    let page = dir.join("page.html");
    let out = gagrasp(&[
        "view",
        "--grasps",
        &arg(&g),
        "--object",
        &arg(&object),
        "--out",
        &arg(&page),
        "--png",
        "/nonexistent-dir/a.png",
    ]);
    assert_refused(
        &out,
        "directory /nonexistent-dir does not exist",
        &dir,
        &["box.stl", "grasps.json"],
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn mismatched_inputs_are_explained() {
    let dir = scratch("mismatch");
    let object = write_object(&dir);
    let g = write_grasps(&dir, grasps(2), "test+box");
    let page = dir.join("page.html");
    let keep = ["box.stl", "grasps.json", "eval.json", "bad.stl"];
    // a report of another grasp file
    let report = write_report(&dir, 3);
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
    assert_refused(
        &out,
        "eval.json: the report covers 3 grasps, the grasp file holds 2",
        &dir,
        &keep,
    );
    // an index the file does not have
    let png = dir.join("a.png");
    let out = gagrasp(&[
        "view",
        "--grasps",
        &arg(&g),
        "--object",
        &arg(&object),
        "--out",
        &arg(&page),
        "--png",
        &arg(&png),
        "--index",
        "5",
    ]);
    assert_refused(&out, "--index 5: ", &dir, &keep);
    // an object name the file does not use
    let out = gagrasp(&[
        "view",
        "--grasps",
        &arg(&g),
        "--object",
        &arg(&object),
        "--out",
        &arg(&page),
        "--object-name",
        "ycb+pear",
    ]);
    assert_refused(
        &out,
        "no grasp of object \"ycb+pear\" (the file names test+box)",
        &dir,
        &keep,
    );
    // a truncated mesh
    let bad = dir.join("bad.stl");
    let bytes = std::fs::read(&object).expect("stl");
    std::fs::write(&bad, &bytes[..bytes.len() / 2]).expect("write");
    let out = gagrasp(&[
        "view",
        "--grasps",
        &arg(&g),
        "--object",
        &arg(&bad),
        "--out",
        &arg(&page),
    ]);
    assert_refused(&out, "bad.stl", &dir, &keep);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_file_of_several_objects_picks_the_mesh_by_name() {
    let dir = scratch("several");
    let object = write_object(&dir);
    let hand = hand::HandModel::shadowhand().expect("hand");
    let g = dir.join("grasps.json");
    let names = ["ycb+pear", "test+box", "ycb+pear", "test+box", "test+box"];
    hand::io::GraspFile::new(
        &hand,
        &hand::GraspSet::from_rows(hand.dof(), grasps(5)).expect("grasp rows"),
        names.iter().map(|s| s.to_string()).collect(),
    )
    .write(&g)
    .expect("grasps");
    let page = dir.join("page.html");
    let out = view_page(&g, &object, &page);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let data = viz::read_viewer_data(&std::fs::read_to_string(&page).expect("page")).expect("data");
    let shown: Vec<usize> = data.grasps.iter().map(|g| g.index).collect();
    assert_eq!(shown, vec![1, 3, 4]);
    // a mesh whose name matches none of them
    let other = dir.join("mug.stl");
    std::fs::copy(&object, &other).expect("copy");
    let out = gagrasp(&[
        "view",
        "--grasps",
        &arg(&g),
        "--object",
        &arg(&other),
        "--out",
        &arg(&page),
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("names 2 objects (test+box, ycb+pear) and none matches the mesh"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_grasp_without_rotation_is_drawn_without_hand_and_said_so() {
    let dir = scratch("norot");
    let object = write_object(&dir);
    let mut rows = grasps(3);
    rows[1][3..9].fill(0.0);
    let g = write_grasps(&dir, rows, "test+box");
    let page = dir.join("page.html");
    let out = view_page(&g, &object, &page);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("1 grasp(s) (first: 1) have no rotation"),
        "{stderr}"
    );
    assert!(page.is_file());
}
