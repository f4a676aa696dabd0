//! navlab plugin ABI (see issue 3).
