//! Raw bindings to IPOPT's C interface. Generated at build time by bindgen.
