//! The tokenizer: source text to tokens, each with its 1-based character column.

use std::format;
use std::string::String;
use std::vec::Vec;

use super::Fault;
use super::limits::{MAX_SOURCE, MAX_TOKENS};

/// What a token is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Tok {
    /// A number literal with its value.
    Num(f64),
    /// A name: `[A-Za-z_][A-Za-z0-9_]*`.
    Ident,
    Plus,
    Minus,
    Star,
    Slash,
    /// `^` or `**`.
    Pow,
    LParen,
    RParen,
    LBracket,
    RBracket,
    Comma,
    /// The end of the source (always the last token).
    End,
}

/// A token, where it starts, and its text as written.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Token {
    pub(crate) tok: Tok,
    /// 1-based character column of the first character.
    pub(crate) col: usize,
    /// The characters of the token (empty for [`Tok::End`]).
    pub(crate) text: String,
}

fn is_name_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

fn is_name_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Splits `src` into tokens; the last one is [`Tok::End`] at column `chars + 1`.
///
/// A source above [`MAX_SOURCE`] bytes is refused at once, and one with more than
/// [`MAX_TOKENS`] tokens at the first token over, so the time spent on an oversized
/// expression is bounded by the limits, not by its size.
pub(crate) fn tokenize(src: &str) -> Result<Vec<Token>, Fault> {
    if src.len() > MAX_SOURCE {
        return Err(Fault::new(
            1,
            format!(
                "expression too large: {} bytes of source, above the limit of {MAX_SOURCE} bytes",
                src.len()
            ),
        ));
    }
    let chars: Vec<char> = src.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        if tokens.len() == MAX_TOKENS {
            return Err(Fault::new(
                i + 1,
                format!(
                    "expression too large: more than {MAX_TOKENS} tokens (numbers, names, operators, brackets); the limit is reached here"
                ),
            ));
        }
        let tok = if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit))
        {
            i = scan_number(&chars, i);
            let text: String = chars[start..i].iter().collect();
            match text.parse::<f64>() {
                Ok(v) => Tok::Num(v),
                Err(_) => return Err(Fault::new(start + 1, format!("malformed number `{text}`"))),
            }
        } else if is_name_start(c) {
            while i < chars.len() && is_name_char(chars[i]) {
                i += 1;
            }
            Tok::Ident
        } else {
            i += 1;
            match c {
                '+' => Tok::Plus,
                '-' => Tok::Minus,
                '*' if chars.get(i) == Some(&'*') => {
                    i += 1;
                    Tok::Pow
                }
                '*' => Tok::Star,
                '/' => Tok::Slash,
                '^' => Tok::Pow,
                '(' => Tok::LParen,
                ')' => Tok::RParen,
                '[' => Tok::LBracket,
                ']' => Tok::RBracket,
                ',' => Tok::Comma,
                _ => {
                    return Err(Fault::new(start + 1, format!("unexpected character `{c}`")));
                }
            }
        };
        tokens.push(Token {
            tok,
            col: start + 1,
            text: chars[start..i].iter().collect(),
        });
    }
    tokens.push(Token {
        tok: Tok::End,
        col: chars.len() + 1,
        text: String::new(),
    });
    Ok(tokens)
}

/// Scans a number starting at `i`: `digits [. digits] [(e|E) [+|-] digits]` or
/// `. digits [...]`. Returns the index just past it. A dangling exponent marker (`2e`,
/// `1e+`) is included so that the caller reports the whole thing as malformed.
fn scan_number(chars: &[char], mut i: usize) -> usize {
    let digits = |mut i: usize| {
        while chars.get(i).is_some_and(char::is_ascii_digit) {
            i += 1;
        }
        i
    };
    i = digits(i);
    if chars.get(i) == Some(&'.') {
        i = digits(i + 1);
    }
    if matches!(chars.get(i), Some('e' | 'E')) {
        i += 1;
        if matches!(chars.get(i), Some('+' | '-')) {
            i += 1;
        }
        i = digits(i);
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(src: &str) -> Vec<Tok> {
        tokenize(src).unwrap().into_iter().map(|t| t.tok).collect()
    }

    #[test]
    fn numbers() {
        assert_eq!(kinds("1"), [Tok::Num(1.0), Tok::End]);
        assert_eq!(kinds("2.5"), [Tok::Num(2.5), Tok::End]);
        assert_eq!(kinds("1e-4"), [Tok::Num(1e-4), Tok::End]);
        assert_eq!(kinds(".5"), [Tok::Num(0.5), Tok::End]);
        assert_eq!(kinds("3."), [Tok::Num(3.0), Tok::End]);
        assert_eq!(kinds("2E+3"), [Tok::Num(2000.0), Tok::End]);
    }

    #[test]
    fn malformed_numbers() {
        assert_eq!(tokenize(" 1e+").unwrap_err().column, 2);
        assert_eq!(tokenize("2e").unwrap_err().column, 1);
    }

    #[test]
    fn operators_and_columns() {
        let toks = tokenize(" x**2 ^ (a_1[0], b)").unwrap();
        let cols: Vec<usize> = toks.iter().map(|t| t.col).collect();
        assert_eq!(cols, [2, 3, 5, 7, 9, 10, 13, 14, 15, 16, 18, 19, 20]);
        assert_eq!(toks[1].tok, Tok::Pow);
        assert_eq!(toks[1].text, "**");
        assert_eq!(toks[4].tok, Tok::LParen);
        assert_eq!(toks[5].text, "a_1");
        assert_eq!(toks[12].tok, Tok::End);
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        let err = tokenize("éé + ?").unwrap_err();
        assert_eq!(err.column, 1);
        let err = tokenize("1 + é").unwrap_err();
        assert_eq!(err.column, 5);
        assert!(err.message.contains('é'));
        assert_eq!(tokenize("2 $ 3").unwrap_err().column, 3);
    }

    #[test]
    fn oversized_sources_are_refused() {
        let long = " ".repeat(MAX_SOURCE + 1);
        let err = tokenize(&long).unwrap_err();
        assert_eq!(err.column, 1);
        assert!(
            err.message
                .contains(&std::format!("{} bytes", MAX_SOURCE + 1))
        );
        assert!(
            err.message
                .contains(&std::format!("limit of {MAX_SOURCE} bytes"))
        );
        // Exactly at the limit: read (and empty).
        assert_eq!(kinds(&" ".repeat(MAX_SOURCE)), [Tok::End]);
        // Too many tokens: refused at the first token over the limit.
        let many = "1+".repeat(MAX_TOKENS / 2) + "1";
        let err = tokenize(&many).unwrap_err();
        assert!(
            err.message
                .contains(&std::format!("more than {MAX_TOKENS} tokens"))
        );
        assert_eq!(err.column, MAX_TOKENS + 1);
        let at_limit = std::format!("{}  ", &many[..many.len() - 2]);
        assert_eq!(tokenize(&at_limit).unwrap().len(), MAX_TOKENS);
    }

    #[test]
    fn lone_dot_is_unexpected() {
        let err = tokenize("1 + .").unwrap_err();
        assert_eq!(err.column, 5);
    }
}
