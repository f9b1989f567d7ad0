//! The `accelcal` command line.
fn main() {
    println!("accelcal {}", env!("CARGO_PKG_VERSION"));
}
