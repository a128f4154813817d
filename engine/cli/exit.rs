//! The exit statuses of every `ambit` command.

/// How a command ended, as its exit status: the same four for every command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exit {
    /// 0: the command did what was asked, and the answer is yes (images within tolerance,
    /// every golden passes).
    Success,
    /// 1: the command ran and the answer is no (over tolerance, a failing golden).
    No,
    /// 2: the command could not answer (bad arguments, an unreadable or invalid input,
    /// mismatched sizes, an output that would overwrite an input, no device).
    CouldNotAnswer,
    /// 130: interrupted (SIGINT, 128 + 2 as shells report it).
    Interrupted,
}

impl Exit {
    /// The numeric status.
    pub const fn code(self) -> u8 {
        match self {
            Exit::Success => 0,
            Exit::No => 1,
            Exit::CouldNotAnswer => 2,
            Exit::Interrupted => 130,
        }
    }

    /// [`Exit::Success`] when `yes`, else [`Exit::No`].
    pub fn answer(yes: bool) -> Exit {
        if yes {
            Exit::Success
        } else {
            Exit::No
        }
    }
}

impl From<Exit> for std::process::ExitCode {
    fn from(e: Exit) -> std::process::ExitCode {
        std::process::ExitCode::from(e.code())
    }
}

#[cfg(test)]
mod tests {
    use super::Exit;

    #[test]
    fn the_codes_are_the_documented_ones() {
        let codes: Vec<u8> = [
            Exit::Success,
            Exit::No,
            Exit::CouldNotAnswer,
            Exit::Interrupted,
        ]
        .iter()
        .map(|e| e.code())
        .collect();
        assert_eq!(codes, [0, 1, 2, 130]);
        assert_eq!(Exit::answer(true), Exit::Success);
        assert_eq!(Exit::answer(false), Exit::No);
    }
}
