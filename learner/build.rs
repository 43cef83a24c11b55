//! Embeds the libtorch library directory as an rpath so binaries, tests and examples of this crate run
//! without LD_LIBRARY_PATH. torch-sys (links = "tch") publishes the directory as DEP_TCH_LIBTORCH_LIB.

fn main() {
    println!("cargo:rerun-if-env-changed=DEP_TCH_LIBTORCH_LIB");
    match std::env::var("DEP_TCH_LIBTORCH_LIB") {
        Ok(lib_dir) if !lib_dir.is_empty() => {
            let target_os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
            if target_os == "linux" || target_os == "macos" {
                println!("cargo:rustc-link-arg=-Wl,-rpath,{lib_dir}");
            }
        }
        _ => println!("cargo:warning=torch-sys did not report its libtorch lib dir; set LD_LIBRARY_PATH to run"),
    }
}
