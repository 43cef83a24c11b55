//! Generates the teleoperation service from `proto/teleop.proto` and ONNX's message types from its own
//! `proto/onnx/onnx.proto`, with a vendored protoc.

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The vendored binary spares every machine a system protoc install.
    let protoc = protoc_bin_vendored::protoc_bin_path()?;
    std::env::set_var("PROTOC", protoc);
    tonic_prost_build::configure().compile_protos(&["proto/teleop.proto"], &["proto"])?;
    tonic_prost_build::configure()
        .build_client(false)
        .build_server(false)
        .compile_protos(&["proto/onnx/onnx.proto"], &["proto/onnx"])?;
    Ok(())
}
