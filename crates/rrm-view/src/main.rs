//! `rrm-view`: see `rrm_view::run`.

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Err(e) = rrm_view::run(&args) {
        eprintln!("rrm-view: {e}");
        std::process::exit(e.status());
    }
}
