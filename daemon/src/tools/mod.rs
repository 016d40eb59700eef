//! Offline entry points of the `clearwayd` binary: kinematics, collision and planning from
//! the shell, reading JSON and writing JSON, for users and for cross-checks in tests.

pub mod collision_cli;
pub mod kinematics_cli;
pub mod plan_cli;

/// The request lines of stdin, each as text or, when it is not UTF-8, as the message to
/// answer it with: a tool answers every line and reads on, so a stray binary line must not
/// end it. Blank lines are skipped.
pub(crate) fn request_lines(input: impl std::io::BufRead) -> impl Iterator<Item = std::io::Result<Result<String, String>>> {
    input.split(b'\n').enumerate().filter_map(|(index, line)| match line {
        Err(e) => Some(Err(e)),
        Ok(bytes) => match String::from_utf8(bytes) {
            Ok(text) if text.trim().is_empty() => None,
            Ok(text) => Some(Ok(Ok(text))),
            Err(e) => Some(Ok(Err(format!("malformed request: line {} is not UTF-8 ({})", index + 1, e.utf8_error())))),
        },
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_line_that_is_not_utf8_is_answered_and_the_next_is_read() {
        let input: &[u8] = b"{\"op\":\"info\"}\n\xff\xfe\n\n  \n{\"op\":\"info\"}";
        let lines: Vec<Result<String, String>> = super::request_lines(input).map(Result::unwrap).collect();
        assert_eq!(lines.len(), 3, "{lines:?}");
        assert_eq!(lines[0].as_deref(), Ok("{\"op\":\"info\"}"));
        assert!(lines[1].as_ref().unwrap_err().contains("line 2 is not UTF-8"), "{lines:?}");
        assert_eq!(lines[2].as_deref(), Ok("{\"op\":\"info\"}"));
    }
}
