//! The checked-in header is the one cbindgen makes of the crate now.

#[test]
fn header_is_current() {
    // The header cbindgen makes of this crate now, against the one checked in.
    // ETSMC_WRITE_HEADER=1 writes it instead (after a change to the C interface).
    let dir = env!("CARGO_MANIFEST_DIR");
    let config = cbindgen::Config::from_file(format!("{dir}/cbindgen.toml")).unwrap();
    let mut builder = cbindgen::Builder::new().with_config(config);
    for file in ["lib.rs", "abi.rs", "status.rs", "f32.rs", "f64.rs"] {
        builder = builder.with_src(format!("{dir}/src/{file}"));
    }
    let mut generated = Vec::new();
    builder.generate().unwrap().write(&mut generated);
    let generated = String::from_utf8(generated).unwrap();
    let path = format!("{dir}/include/etsmc.h");
    if std::env::var_os("ETSMC_WRITE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "include/etsmc.h is stale: regenerate it with ETSMC_WRITE_HEADER=1 cargo test --release --manifest-path crates/etsmc-ffi/Cargo.toml header"
    );
}
