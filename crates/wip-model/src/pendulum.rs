//! The pendulum study of the paper, section 3.
