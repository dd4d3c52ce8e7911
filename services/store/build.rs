// sqlx's `migrate!` embeds the migrations it saw at compile time; rebuild
// when one is added, not only when an existing one changes.
fn main() {
    println!("cargo:rerun-if-changed=../../migrations");
}
