//! CPU feature dispatch: the kernels are compiled twice, the second time with AVX2 enabled (no
//! FMA, so the same bits), and take that build where the CPU has AVX2.

/// Whether the kernels take their AVX2 path (the CPU has AVX2). Read once.
pub fn use_avx2() -> bool {
    static USE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *USE.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            std::is_x86_feature_detected!("avx2")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    })
}
