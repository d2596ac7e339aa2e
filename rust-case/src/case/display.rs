//! Numbers as people read them: in messages (a value as the user would have written it) and
//! in tables (a chosen number of significant digits).

/// A value as the user would have written it: its shortest exact representation, plain for
/// `0.01 ≤ |v| < 1e6` and with an exponent otherwise (`3.5045e-4`, not `0.00035045`).
pub fn show(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-2..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `v` to `digits` significant digits: plain for `0.01 ≤ |v| < 1e5`, else `d.ddde-5` style.
///
/// The rounding is done on the shortest decimal representation of `v`, half away from zero,
/// as a person rounds the number they see: 0.35045 becomes 0.3505 (Rust's `{:.4}` rounds the
/// binary value, 0.350449999…, to 0.3504).
pub fn significant(v: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if v == 0.0 {
        return if digits > 1 {
            format!("0.{}", "0".repeat(digits - 1))
        } else {
            "0".into()
        };
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let sci = format!("{:e}", v.abs());
    let (mantissa, exp) = sci.split_once('e').expect("{:e} has an exponent");
    let mut exp: i32 = exp.parse().expect("{:e} exponent is an integer");
    let mut ds: Vec<u8> = mantissa
        .bytes()
        .filter(u8::is_ascii_digit)
        .map(|b| b - b'0')
        .collect();
    if ds.len() > digits {
        let round_up = ds[digits] >= 5;
        ds.truncate(digits);
        if round_up {
            let mut k = digits;
            loop {
                if k == 0 {
                    ds.insert(0, 1);
                    ds.truncate(digits);
                    exp += 1;
                    break;
                }
                k -= 1;
                if ds[k] == 9 {
                    ds[k] = 0;
                } else {
                    ds[k] += 1;
                    break;
                }
            }
        }
    }
    ds.resize(digits, 0);
    let text: String = ds.iter().map(|d| char::from(b'0' + d)).collect();
    let sign = if v < 0.0 { "-" } else { "" };
    if (-2..5).contains(&exp) {
        let point = exp + 1; // digits before the decimal point
        let body = if point <= 0 {
            format!("0.{}{}", "0".repeat((-point) as usize), text)
        } else if point as usize >= digits {
            format!("{}{}", text, "0".repeat(point as usize - digits))
        } else {
            format!("{}.{}", &text[..point as usize], &text[point as usize..])
        };
        format!("{sign}{body}")
    } else if digits == 1 {
        format!("{sign}{text}e{exp}")
    } else {
        format!("{sign}{}.{}e{exp}", &text[..1], &text[1..])
    }
}

/// [`significant`] with 6 digits and the trailing zeros of the fraction removed: derived
/// values in messages (`2.15e-4`, not `2.1499999999999997e-4`).
pub fn approx(v: f64) -> String {
    let s = significant(v, 6);
    let (mantissa, exp) = match s.split_once('e') {
        Some((m, e)) => (m.to_string(), format!("e{e}")),
        None => (s.clone(), String::new()),
    };
    let mantissa = if mantissa.contains('.') {
        mantissa
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_string()
    } else {
        mantissa
    };
    format!("{mantissa}{exp}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_as_printed_by_check() {
        assert_eq!(significant(1.0e-3, 2), "1.0e-3");
        assert_eq!(significant(1.6666666666666667e-5, 4), "1.667e-5");
        assert_eq!(significant(4.996666666666667, 2), "5.0");
        assert_eq!(significant(1.63 * 0.215e-3 * 1e3, 4), "0.3505");
        assert_eq!(significant(0.018985, 4), "0.01899");
        assert_eq!(significant(9.9996, 4), "10.00");
        assert_eq!(significant(99996.0, 4), "1.000e5");
        assert_eq!(significant(243.0, 2), "240");
        assert_eq!(significant(-0.25, 3), "-0.250");
        assert_eq!(significant(0.0, 3), "0.00");
        assert_eq!(significant(7e-4, 1), "7e-4");
    }

    #[test]
    fn show_and_approx() {
        assert_eq!(show(0.35045e-3), "3.5045e-4");
        assert_eq!(show(0.0045), "4.5e-3");
        assert_eq!(show(0.06), "0.06");
        assert_eq!(show(-1000.0), "-1000");
        assert_eq!(approx(2.1499999999999997e-4), "2.15e-4");
        assert_eq!(approx(0.25), "0.25");
        assert_eq!(approx(1.0), "1");
    }
}
