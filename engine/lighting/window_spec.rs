//! [`WindowSpec`]: an SH window as a user writes it (`ambit ambient fit --window`):
//! `hanning:W`, `sinc4:W`, `bands:B0,B1,B2`, or `cmgen`, the sinc⁴ window whose cutoff
//! Filament's cmgen picks for the environment at hand ([`crate::lighting::sh::cmgen_window`]).
//! Parsed with [`std::str::FromStr`], written back with [`std::fmt::Display`].
#![forbid(unsafe_code)]

use std::fmt;
use std::str::FromStr;

use crate::lighting::environment::Environment;
use crate::lighting::sh::{self, Window};

/// An SH window, fixed or chosen from the environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WindowSpec {
    /// This window, whatever the environment.
    Fixed(Window),
    /// cmgen's automatic sinc⁴ window for the environment's own SH9 projection.
    Cmgen,
}

impl WindowSpec {
    /// The window to apply to `env`'s coefficients.
    pub fn resolve(&self, env: &Environment) -> Window {
        match self {
            WindowSpec::Fixed(w) => *w,
            WindowSpec::Cmgen => sh::cmgen_window(&sh::project(env)),
        }
    }
}

/// A window that does not parse; the message names the text and the accepted forms.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{text}: expected hanning:W, sinc4:W, cmgen or bands:B0,B1,B2")]
pub struct WindowSpecError {
    /// The text that did not parse.
    pub text: String,
}

impl FromStr for WindowSpec {
    type Err = WindowSpecError;

    /// `cmgen`, `hanning:W` or `sinc4:W` (`W > 0`), or `bands:B0,B1,B2` (each `≥ 0`); every
    /// number finite.
    fn from_str(text: &str) -> Result<WindowSpec, WindowSpecError> {
        let bad = || WindowSpecError { text: text.into() };
        if text == "cmgen" {
            return Ok(WindowSpec::Cmgen);
        }
        let (name, value) = text.split_once(':').ok_or_else(bad)?;
        let numbers: Vec<f64> = value
            .split(',')
            .map(|v| v.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| bad())?;
        if numbers.iter().any(|v| !v.is_finite() || *v < 0.0) {
            return Err(bad());
        }
        Ok(WindowSpec::Fixed(match (name, &numbers[..]) {
            ("hanning", &[w]) if w > 0.0 => Window::Hanning { w },
            ("sinc4", &[w]) if w > 0.0 => Window::Sinc4 { w },
            ("bands", &[b0, b1, b2]) => Window::BandScale([b0, b1, b2]),
            _ => return Err(bad()),
        }))
    }
}

impl fmt::Display for WindowSpec {
    /// The form [`WindowSpec::from_str`] reads (`none` for no window, which it does not).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            WindowSpec::Cmgen => f.write_str("cmgen"),
            WindowSpec::Fixed(Window::None) => f.write_str("none"),
            WindowSpec::Fixed(Window::Hanning { w }) => write!(f, "hanning:{w}"),
            WindowSpec::Fixed(Window::Sinc4 { w }) => write!(f, "sinc4:{w}"),
            WindowSpec::Fixed(Window::BandScale([a, b, c])) => write!(f, "bands:{a},{b},{c}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_form_parses_and_prints_back() {
        for (text, window) in [
            ("hanning:2.5", WindowSpec::Fixed(Window::Hanning { w: 2.5 })),
            ("sinc4:3", WindowSpec::Fixed(Window::Sinc4 { w: 3.0 })),
            (
                "bands:1,0.5,0.25",
                WindowSpec::Fixed(Window::BandScale([1.0, 0.5, 0.25])),
            ),
            ("cmgen", WindowSpec::Cmgen),
        ] {
            let parsed: WindowSpec = text.parse().unwrap();
            assert_eq!(parsed, window, "{text}");
            assert_eq!(parsed.to_string(), text);
        }
        assert_eq!(
            "bands: 1, 0 ,2".parse::<WindowSpec>().unwrap(),
            WindowSpec::Fixed(Window::BandScale([1.0, 0.0, 2.0]))
        );
    }

    #[test]
    fn malformed_windows_are_refused_naming_the_text() {
        for text in [
            "cosine:2",
            "hanning",
            "hanning:0",
            "hanning:-1",
            "sinc4:1,2",
            "bands:1,2",
            "bands:1,-0.5,0",
            "bands:1,nan,0",
            "hanning:inf",
            "hanning:x",
            "",
        ] {
            let e = text.parse::<WindowSpec>().unwrap_err();
            assert_eq!(e.text, text);
            assert_eq!(
                e.to_string(),
                format!("{text}: expected hanning:W, sinc4:W, cmgen or bands:B0,B1,B2")
            );
        }
    }
}
