//! Temporary: writes every task's splits for the SplitMix64 byte-identity check.
fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap());
    std::fs::create_dir_all(&out).unwrap();
    use lingo_suite::task::{Split, Task};
    for task in Task::ALL {
        for (split, n) in [(Split::Train, 40), (Split::Val, 20), (Split::Test, 200)] {
            let eps = lingo_suite::dataset::generate_split(task, split, n, None).unwrap();
            lingo_suite::dataset::write(&lingo_suite::dataset::file_name(&out, task, split), &eps).unwrap();
        }
    }
}
