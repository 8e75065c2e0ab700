//! The Python package's own tests (pytest, `crates/py/tests/*.py`) on the extension module this
//! `cargo test` built: `target/<profile>/deps/lib_gagrasp.so` (`cargo test --workspace` builds it
//! with everything else) is staged as `gagrasp/_gagrasp.abi3.so`
//! beside the package's Python files, and pytest runs with `$GAGRASP_PYTHON`, a Python that has
//! numpy and pytest (.ci/run makes one). Without `$GAGRASP_PYTHON` the test says `skipped`.

use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
use std::path::{Path, PathBuf};
use std::process::Command;

/// `target/<profile>`: where cargo put the binaries, and in `deps/` this test and the libraries.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test's own path");
    exe.ancestors()
        .nth(2)
        .expect("target/<profile>/deps/<test>")
        .to_path_buf()
}

/// A package folder holding the Python sources and the built module.
fn stage_package(profile: &Path) -> PathBuf {
    let root = profile.join("python-package");
    let package = root.join("gagrasp");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&package).expect("staging folder");
    let sources = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/gagrasp");
    for entry in std::fs::read_dir(&sources).expect("the package's Python sources") {
        let path = entry.expect("a source").path();
        let keep = path
            .extension()
            .is_some_and(|e| e == "py" || e == "pyi" || e == "typed");
        if keep {
            std::fs::copy(&path, package.join(path.file_name().expect("a file name")))
                .expect("copy a source");
        }
    }
    let built = format!("{DLL_PREFIX}_gagrasp{DLL_SUFFIX}");
    std::fs::copy(
        profile.join("deps").join(built),
        package.join("_gagrasp.abi3.so"),
    )
    .expect("the extension module cargo built");
    root
}

/// The engines the module was built with, which its `engines()` must list.
fn sim_engines() -> &'static str {
    if cfg!(feature = "mujoco") {
        "rapier,mujoco"
    } else {
        "rapier"
    }
}

#[test]
fn the_python_package_passes_its_tests() {
    let Some(python) = std::env::var_os("GAGRASP_PYTHON") else {
        eprintln!("skipped: set GAGRASP_PYTHON to a Python with numpy and pytest (.ci/run does)");
        return;
    };
    let profile = profile_dir();
    let root = stage_package(&profile);
    let tests = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let out = Command::new(python)
        .args(["-m", "pytest", "-q", "-p", "no:cacheprovider"])
        .arg(&tests)
        .env("PYTHONPATH", &root)
        .env("GAGRASP_BIN", profile.join("gagrasp"))
        .env("GAGRASP_ENGINES", sim_engines())
        .output()
        .expect("runs pytest");
    let report = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{report}");
    assert!(out.status.success(), "pytest failed:\n{report}");
}
