//! Memory layout: QEMU's mps2-an385 (Cortex-M3; code at 0x0, SRAM at 0x2000_0000; 1 MiB / 256 KiB
//! used) runs both the thumbv7m and the thumbv6m build: ARMv6-M is a subset of ARMv7-M, so the
//! M3 model executes the M0 binary instruction for instruction. (QEMU's only Cortex-M0 machine,
//! `microbit`, has 16 KiB of RAM: it gives the same counts for the 1- and 2-joint shapes and
//! cannot hold the 6-joint harness.)
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    let (flash_k, ram_k) = (1024, 256);
    std::fs::write(
        out.join("memory.x"),
        format!("MEMORY\n{{\n  FLASH : ORIGIN = 0x00000000, LENGTH = {flash_k}K\n  RAM : ORIGIN = 0x20000000, LENGTH = {ram_k}K\n}}\n"),
    )
    .expect("write memory.x");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=build.rs");
}
