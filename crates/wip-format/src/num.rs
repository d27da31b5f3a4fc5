//! How numbers are written: short in messages, exact and compact in CSV.
//!
//! - [`short`]: a few significant digits (6), in exponent form when the
//!   magnitude is below 1e-4 or from 1e6 on (`1e308`, not 309 digits).
//! - [`given`]: a number the user wrote, exactly (shortest round trip).
//! - [`grid_time`]: a time on the grid, computed from its node index
//!   (`k · h`) and written to 10 significant digits, so that the rounding of
//!   the product does not show (`0.3`, not `0.30000000000000004`).
//! - [`csv`]: the shortest text that reads back to the same `f64`, with an
//!   exponent when the magnitude is below 1e-5 or from 1e16 on
//!   (`1.5990250355182585e-34`, not 50 digits).
//! - [`count`]: a count with its noun, singular for one (`1 iteration`).

/// `x` to `digits` significant digits, trailing zeros removed; exponent form
/// (`1.5e-7`, `1e308`) outside `[1e-4, 1e6)`.
pub fn significant(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-4..1e6).contains(&a) {
        let decimals = (digits as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{x:.decimals$}");
        // Rounding may carry into a new digit (999999.5 -> "1000000"): still fine.
        trim_zeros(&s)
    } else {
        let s = format!("{x:.prec$e}", prec = digits - 1);
        match s.split_once('e') {
            Some((m, e)) => format!("{}e{e}", trim_zeros(m)),
            None => s,
        }
    }
}

/// `n` and the noun, singular for one: "1 iteration", "0 iterations", "2 steps".
pub fn count(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// A number for a message: 6 significant digits (see the module doc).
pub fn short(x: f64) -> String {
    significant(x, 6)
}

/// A number a user gave, for a message: the shortest text that reads back
/// to it (`1000001`, not `1e6`; `5e-324`, not 324 digits), with an exponent
/// outside `[1e-4, 1e15)`.
pub fn given(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The time of node `node` on the grid of step `h`, for a message.
pub fn grid_time(node: usize, h: f64) -> String {
    significant(node as f64 * h, 10)
}

/// A number for CSV: the shortest round-trip text (see the module doc).
pub fn csv(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_singular_for_one() {
        assert_eq!(count(1, "iteration"), "1 iteration");
        assert_eq!(count(0, "iteration"), "0 iterations");
        assert_eq!(count(25, "step"), "25 steps");
    }

    #[test]
    fn messages_get_a_few_digits_and_exponents_when_large_or_small() {
        assert_eq!(short(1e308), "1e308");
        assert_eq!(short(-1.2345678e-9), "-1.23457e-9");
        assert_eq!(short(0.30000000000000004), "0.3");
        assert_eq!(short(3.3099999999), "3.31");
        assert_eq!(short(123456.7), "123457");
        assert_eq!(short(2.5e6), "2.5e6");
        assert_eq!(short(0.0), "0");
        assert_eq!(short(f64::NAN), "NaN");
        assert!(short(f64::MAX).len() < 12);
    }

    #[test]
    fn grid_times_come_from_the_node_index() {
        // 3 · 0.1 is 0.30000000000000004 in binary; the message says 0.3.
        assert_eq!(grid_time(3, 0.1), "0.3");
        assert_eq!(grid_time(123_457, 0.001), "123.457");
        assert_eq!(grid_time(0, 0.05), "0");
    }

    #[test]
    fn csv_numbers_read_back_exactly_and_stay_short() {
        for x in [
            1.5990250355182585e-34,
            0.05,
            -0.30000000000000004,
            1e300,
            123456789.125,
            4.9e-324,
            -2.5e-6,
            0.0,
        ] {
            let s = csv(x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
            assert!(s.len() <= 24, "{s}");
        }
        assert_eq!(csv(1.5990250355182585e-34), "1.5990250355182585e-34");
        assert_eq!(csv(0.05), "0.05");
    }
}
