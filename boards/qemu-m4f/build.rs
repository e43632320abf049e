//! Two memory layouts on the mps2-an386 map (code at 0x0, SRAM at 0x2000_0000):
//! `drive` — 128 KiB flash / 32 KiB RAM, an STM32G431's, for the binaries whose footprint we
//! report (`drive1`, `drive6`); `bench` — 1 MiB / 256 KiB for the measurement harnesses (`pil`,
//! `insn`), the lock-step closed loop (`closed_loop`) and the link-driven drive (`drive_link`),
//! which carry several controller shapes and I/O buffers a drive does not need.
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    for (name, flash_k, ram_k, bins) in [
        ("drive", 128, 32, &["drive1", "drive6"][..]),
        ("bench", 1024, 256, &["pil", "insn", "closed_loop", "drive_link"][..]),
    ] {
        let dir = out.join(name);
        std::fs::create_dir_all(&dir).expect("create memory layout dir");
        std::fs::write(
            dir.join("memory.x"),
            format!("MEMORY\n{{\n  FLASH : ORIGIN = 0x00000000, LENGTH = {flash_k}K\n  RAM : ORIGIN = 0x20000000, LENGTH = {ram_k}K\n}}\n"),
        )
        .expect("write memory.x");
        for bin in bins {
            // Two arguments: flip-link only recognizes `-L <dir>` when scanning for memory.x.
            println!("cargo:rustc-link-arg-bin={bin}=-L");
            println!("cargo:rustc-link-arg-bin={bin}={}", dir.display());
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
}
