//! Generates the message types and gRPC services from `proto/hover.proto` with a vendored protoc.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The vendored binary spares every machine a system protoc install.
    let protoc = protoc_bin_vendored::protoc_bin_path()?;
    std::env::set_var("PROTOC", protoc);
    tonic_prost_build::configure()
        .bytes(".")
        .generate_default_stubs(true)
        .compile_protos(&["proto/hover.proto"], &["proto"])?;
    Ok(())
}
