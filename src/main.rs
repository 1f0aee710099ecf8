use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("dump") => {
            let files: Vec<&String> = args[1..]
                .iter()
                .filter(|a| !a.starts_with("--") && *a != "json")
                .collect();
            for file in files {
                let record = luxlint::dump::layer_record(&PathBuf::from(file));
                println!("{record}");
            }
            ExitCode::SUCCESS
        }
        _ => {
            eprintln!("usage: luxlint dump --format json FILE...");
            ExitCode::from(2)
        }
    }
}
