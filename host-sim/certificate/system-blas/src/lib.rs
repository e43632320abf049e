//! BLAS and LAPACK (the Fortran symbols `blas-sys` and `lapack-sys` declare) from the system
//! OpenBLAS; this crate has no code, only the link directive of its build script.
#![cfg_attr(not(test), no_std)]

unsafe extern "C" {
    /// OpenBLAS's thread count for its own kernels (`openblas_set_num_threads`, in every OpenBLAS
    /// build, the pthread and OpenMP ones included).
    fn openblas_set_num_threads(num_threads: core::ffi::c_int);
}

/// Make OpenBLAS run its kernels on the calling thread only. Clarabel's PSD cones call it on
/// matrices of order ~10; OpenBLAS's worker threads then only contend with the caller's own
/// threads (rayon): the SDP certificate of planar2 took 270 s wall for 30 s CPU with them.
pub fn single_threaded() {
    // SAFETY: an FFI setter of OpenBLAS's global thread count with an integer argument, no
    // pointers; `certificate` calls it once, before its search starts threads.
    unsafe { openblas_set_num_threads(1) }
}
