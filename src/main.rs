fn main() {
    println!("luxlint");
}
