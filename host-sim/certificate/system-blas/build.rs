//! `-lopenblas` from here, a dependency of Clarabel, so that the linker sees it after Clarabel's
//! objects (a library linked from `host-sim` itself precedes them and `--as-needed` drops it).
fn main() {
    println!("cargo:rustc-link-lib=dylib=openblas");
    println!("cargo:rerun-if-changed=build.rs");
}
