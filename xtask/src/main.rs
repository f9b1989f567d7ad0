//! Project automation.
fn main() {
    eprintln!("usage: cargo xtask <test|serve|dist|bench|fuzz>");
    std::process::exit(2);
}
