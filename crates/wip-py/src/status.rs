//! A plan's status as a member name of the enum `wip.Status`.
//!
//! The plan document says it in words (`"solved"`, `"interrupted"`, `"time
//! limit of 5 s reached"`, or IPOPT's status described); the name is the
//! stopping reason or IPOPT's status in capitals
//! (`MAXIMUM_ITERATIONS_EXCEEDED`), `OTHER` for words no solve writes.

use ipopt::SolveStatus;

/// Every IPOPT return code (`IpReturnCodes_inc.h`).
const IPOPT_CODES: [i32; 19] = [
    0, 1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -10, -11, -12, -13, -100, -101, -102, -199,
];

/// The `wip.Status` member of a plan's `status` words.
pub fn status_name(words: &str) -> String {
    if words == "solved" {
        return "SOLVED".into();
    }
    if words == "interrupted" {
        return "INTERRUPTED".into();
    }
    if words.starts_with("time limit of ") {
        return "TIME_LIMIT".into();
    }
    IPOPT_CODES
        .iter()
        .map(|&c| SolveStatus::from_code(c))
        .find(|s| s.describe() == words)
        .map_or("OTHER".into(), |s| s.name().to_uppercase())
}
