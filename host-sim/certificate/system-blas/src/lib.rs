//! BLAS and LAPACK (the Fortran symbols `blas-sys` and `lapack-sys` declare) from the system
//! OpenBLAS; this crate has no code, only the link directive of its build script.
#![cfg_attr(not(test), no_std)]
