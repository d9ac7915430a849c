//! Regenerates the paper's figures without the CLI:
//! `cargo run --release -p dmpkit-plot --example figures -- OUT_DIR [--lasa DIR] [FIG…]`.
use dmpkit_plot::figures::{all_pass, check_table, generate_all, FiguresOptions};

fn main() -> std::process::ExitCode {
    let mut args = std::env::args().skip(1);
    let mut o = FiguresOptions::new(args.next().unwrap_or_else(|| "docs/figures".into()));
    while let Some(a) = args.next() {
        if a == "--lasa" {
            o.lasa = args.next().map(Into::into);
        } else {
            o.only.push(a);
        }
    }
    match generate_all(&o, |id| eprintln!("Figure {id}…")) {
        Ok(r) => {
            print!("{}", check_table(&r));
            if all_pass(&r) {
                std::process::ExitCode::SUCCESS
            } else {
                std::process::ExitCode::FAILURE
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
