//! Embeds the libtorch library directory as an rpath so `hover-train` runs without LD_LIBRARY_PATH.
//! torch-sys (links = "tch") publishes the directory to its direct dependents as DEP_TCH_LIBTORCH_LIB.

fn main() {
    println!("cargo:rerun-if-env-changed=DEP_TCH_LIBTORCH_LIB");
    if let Ok(lib_dir) = std::env::var("DEP_TCH_LIBTORCH_LIB") {
        let target_os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
        if !lib_dir.is_empty() && (target_os == "linux" || target_os == "macos") {
            println!("cargo:rustc-link-arg=-Wl,-rpath,{lib_dir}");
        }
    }
}
