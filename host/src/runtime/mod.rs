pub mod ffi_bridge;
