//! Helpers shared by the integration tests, and the fuzzer's mutator (`mutate`).

pub mod mutate;

use std::path::PathBuf;

/// A file of the project's shared data (`registry::shared_dir()`: ../shared beside the
/// repository, or $RRM_SHARED), or None with the reason printed when it is absent, so that a
/// fresh clone without the data skips the test. Under RRM_REQUIRE_SHARED=1 (CI) a missing file
/// fails instead.
pub fn shared_file(rel: &str) -> Option<PathBuf> {
    let path = rrm_core::scene::registry::shared_dir().join(rel);
    if path.is_file() {
        return Some(path);
    }
    let why = format!(
        "needs the shared file {}: put the project's shared/ folder beside the repository or \
         set RRM_SHARED to it",
        path.display()
    );
    if std::env::var("RRM_REQUIRE_SHARED").as_deref() == Ok("1") {
        panic!("RRM_REQUIRE_SHARED=1 but the test {why}");
    }
    eprintln!("SKIPPED: this test {why}");
    None
}
