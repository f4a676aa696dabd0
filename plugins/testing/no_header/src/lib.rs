//! `navlab_test_no_header` — a test fixture: an ordinary shared library that loads
//! fine but exports no abi_stable root module header, so the host must report it as
//! "not a navlab plugin" (not as "not a library").

/// Something to export, so that the library is a real, non-empty cdylib.
#[no_mangle]
pub extern "C" fn navlab_test_no_header_answer() -> u32 {
    42
}
