//! A safe layer over IPOPT.
