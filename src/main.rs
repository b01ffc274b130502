use clap::Parser;

fn main() {
    let cli = qsr_sched::cli::Cli::parse();
    match qsr_sched::cli::run(cli) {
        Ok(out) => {
            print!("{out}");
            if !out.ends_with('\n') {
                println!();
            }
        }
        Err(e) => {
            eprintln!("qsr-sched: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
