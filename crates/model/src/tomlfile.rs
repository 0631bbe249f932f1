//! TOML input files (dispersions, missions): one-line errors naming the line.

/// A TOML parse or type error of `text` as one line, `line N: message`: the message's first line,
/// escaped, cut at 200 characters so that a huge key or value quoted in it stays one line.
pub fn error_line(text: &str, e: &toml::de::Error) -> String {
    let first = e.message().lines().next().unwrap_or("invalid TOML").trim();
    let mut msg: String = first
        .chars()
        .take(200)
        .collect::<String>()
        .escape_debug()
        .to_string();
    if first.chars().count() > 200 {
        msg.push('…');
    }
    match e.span().map(|s| line_at(text, s.start)) {
        Some(l) => format!("line {l}: {msg}"),
        None => msg,
    }
}

/// The 1-based line of byte offset `at` in `text` (clamped to its end).
pub fn line_at(text: &str, at: usize) -> usize {
    let at = at.min(text.len());
    // An offset inside a multi-byte character counts on the line it starts.
    let at = (0..=at)
        .rev()
        .find(|i| text.is_char_boundary(*i))
        .unwrap_or(0);
    text[..at].matches('\n').count() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_their_line() {
        let text = "a = 1\nb = \"x\"\nc = [1,\n";
        let e = toml::from_str::<toml::Table>(text).unwrap_err();
        let line = error_line(text, &e);
        assert!(
            line.starts_with("line 3:") || line.starts_with("line 4:"),
            "{line}"
        );
        assert_eq!(line_at("ab\ncd", 3), 2);
        assert_eq!(line_at("ab", 99), 1);
    }
}
