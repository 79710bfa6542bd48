//! The parser: tokens to a flat syntax tree, resolving every name on the way.
//!
//! Recursive descent, one function per precedence level:
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary (('^' | '**') unary)?      right associative, tighter than unary minus
//! primary := number | name | function '(' args ')' | 'x' '[' integer ']' | '(' expr ')'
//! ```
//!
//! Every nesting goes through `unary`, which counts its depth and gives up beyond
//! [`MAX_NESTING`], so the recursion is bounded. The `+ - * /` chains are loops, so long
//! sums do not nest. Nodes are pushed after their operands: children always precede
//! their parents in [`Parsed::nodes`], which lets later passes work in one forward loop.

use std::collections::HashMap;
use std::format;
use std::string::String;
use std::vec::Vec;

use super::Fault;
use super::func::{self, Builtin, F1, F2};
use super::lexer::{Tok, Token, tokenize};

/// Deepest nesting of parentheses, unary signs, exponents and calls accepted.
pub(crate) const MAX_NESTING: usize = 200;

/// A node of the syntax tree; operands are indices into [`Parsed::nodes`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Ast {
    /// A literal or a named constant.
    Const(f64),
    /// The time.
    T,
    /// A component of the state.
    X(u32),
    /// A reference to the definition with this index.
    Def(u32),
    /// A one-argument operation.
    Un(F1, u32),
    /// A two-argument operation.
    Bin(F2, u32, u32),
}

/// What names mean while parsing.
pub(crate) struct Scope<'a> {
    /// State dimension.
    pub(crate) m: usize,
    /// Definition names and their indices.
    pub(crate) defs: &'a HashMap<String, u32>,
}

/// A parsed expression.
#[derive(Debug)]
pub(crate) struct Parsed {
    /// The nodes, operands before the nodes using them.
    pub(crate) nodes: Vec<Ast>,
    /// Index of the root node.
    pub(crate) root: u32,
    /// The definitions referenced, with the column of each reference.
    pub(crate) refs: Vec<(u32, usize)>,
}

/// Parses `src` in `scope`.
pub(crate) fn parse(src: &str, scope: &Scope<'_>) -> Result<Parsed, Fault> {
    let toks = tokenize(src)?;
    if toks.len() == 1 {
        return Err(Fault::new(1, "empty expression".into()));
    }
    let mut p = Parser {
        toks,
        pos: 0,
        depth: 0,
        scope,
        nodes: Vec::new(),
        refs: Vec::new(),
    };
    let root = p.expr()?;
    let next = p.peek();
    match next.tok {
        Tok::End => Ok(Parsed {
            nodes: p.nodes,
            root,
            refs: p.refs,
        }),
        Tok::RParen => Err(Fault::new(
            next.col,
            "unbalanced parentheses: this `)` has no matching `(`".into(),
        )),
        _ => Err(unexpected(next, "an operator or the end of the expression")),
    }
}

/// The error for finding `tok` where `expected` should be.
fn unexpected(tok: &Token, expected: &str) -> Fault {
    if tok.tok == Tok::End {
        Fault::new(
            tok.col,
            format!("unexpected end of expression: expected {expected}"),
        )
    } else {
        Fault::new(
            tok.col,
            format!("unexpected `{}`: expected {expected}", tok.text),
        )
    }
}

const OPERAND: &str = "a number, a name or `(`";

struct Parser<'a> {
    toks: Vec<Token>,
    pos: usize,
    depth: usize,
    scope: &'a Scope<'a>,
    nodes: Vec<Ast>,
    refs: Vec<(u32, usize)>,
}

impl Parser<'_> {
    /// The current token (the final `End` once the tokens are used up).
    fn peek(&self) -> &Token {
        let last = self.toks.len() - 1;
        &self.toks[self.pos.min(last)]
    }

    fn advance(&mut self) {
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
    }

    /// Takes the current token if it is `tok`.
    fn eat(&mut self, tok: Tok) -> bool {
        let found = self.peek().tok == tok;
        if found {
            self.advance();
        }
        found
    }

    fn push(&mut self, node: Ast) -> u32 {
        self.nodes.push(node);
        (self.nodes.len() - 1) as u32
    }

    fn expr(&mut self) -> Result<u32, Fault> {
        let mut lhs = self.term()?;
        loop {
            let op = match self.peek().tok {
                Tok::Plus => F2::Add,
                Tok::Minus => F2::Sub,
                _ => return Ok(lhs),
            };
            self.advance();
            let rhs = self.term()?;
            lhs = self.push(Ast::Bin(op, lhs, rhs));
        }
    }

    fn term(&mut self) -> Result<u32, Fault> {
        let mut lhs = self.unary()?;
        loop {
            let op = match self.peek().tok {
                Tok::Star => F2::Mul,
                Tok::Slash => F2::Div,
                _ => return Ok(lhs),
            };
            self.advance();
            let rhs = self.unary()?;
            lhs = self.push(Ast::Bin(op, lhs, rhs));
        }
    }

    fn unary(&mut self) -> Result<u32, Fault> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(Fault::new(
                self.peek().col,
                format!("expression nested too deeply (more than {MAX_NESTING} levels)"),
            ));
        }
        let result = if self.eat(Tok::Minus) {
            self.unary().map(|a| self.push(Ast::Un(F1::Neg, a)))
        } else if self.eat(Tok::Plus) {
            self.unary()
        } else {
            self.power()
        };
        self.depth -= 1;
        result
    }

    fn power(&mut self) -> Result<u32, Fault> {
        let base = self.primary()?;
        if self.eat(Tok::Pow) {
            let exponent = self.unary()?;
            Ok(self.push(Ast::Bin(F2::Pow, base, exponent)))
        } else {
            Ok(base)
        }
    }

    fn primary(&mut self) -> Result<u32, Fault> {
        let tok = self.peek().clone();
        match tok.tok {
            Tok::Num(v) => {
                self.advance();
                Ok(self.push(Ast::Const(v)))
            }
            Tok::Ident => {
                self.advance();
                self.name(&tok)
            }
            Tok::LParen => {
                self.advance();
                let inner = self.expr()?;
                let next = self.peek();
                match next.tok {
                    Tok::RParen => {
                        self.advance();
                        Ok(inner)
                    }
                    Tok::End => Err(unclosed_paren(&tok)),
                    _ => Err(unexpected(next, "an operator or `)`")),
                }
            }
            _ => Err(unexpected(&tok, OPERAND)),
        }
    }

    /// A name just taken: a function call, a variable, a constant or a definition.
    fn name(&mut self, tok: &Token) -> Result<u32, Fault> {
        let name = tok.text.as_str();
        let called = self.peek().tok == Tok::LParen;
        if let Some(builtin) = func::lookup(name) {
            if !called {
                return Err(Fault::new(
                    tok.col,
                    format!("function `{name}` must be called with its arguments in parentheses"),
                ));
            }
            return self.call(tok, builtin);
        }
        let known = func::RESERVED.contains(&name) || self.scope.defs.contains_key(name);
        if called {
            let message = if known {
                format!("`{name}` is not a function")
            } else {
                format!("unknown function `{name}`")
            };
            return Err(Fault::new(tok.col, message));
        }
        match name {
            "t" => Ok(self.push(Ast::T)),
            "pi" => Ok(self.push(Ast::Const(core::f64::consts::PI))),
            "e" => Ok(self.push(Ast::Const(core::f64::consts::E))),
            "x" => self.state(tok),
            _ => match self.scope.defs.get(name) {
                Some(&d) => {
                    self.refs.push((d, tok.col));
                    Ok(self.push(Ast::Def(d)))
                }
                None => Err(Fault::new(tok.col, format!("unknown name `{name}`"))),
            },
        }
    }

    /// The arguments of a call to `builtin`, named by `tok`, whose `(` is the current token.
    fn call(&mut self, tok: &Token, builtin: Builtin) -> Result<u32, Fault> {
        let open = self.peek().clone();
        self.advance();
        let mut args = Vec::new();
        if !self.eat(Tok::RParen) {
            loop {
                args.push(self.expr()?);
                let next = self.peek();
                match next.tok {
                    Tok::Comma => self.advance(),
                    Tok::RParen => {
                        self.advance();
                        break;
                    }
                    Tok::End => return Err(unclosed_paren(&open)),
                    _ => return Err(unexpected(next, "`,` or `)`")),
                }
            }
        }
        match (builtin, args.as_slice()) {
            (Builtin::One(f), &[a]) => Ok(self.push(Ast::Un(f, a))),
            (Builtin::Two(f), &[a, b]) => Ok(self.push(Ast::Bin(f, a, b))),
            _ => {
                let expected = builtin.arity();
                let plural = if expected == 1 { "" } else { "s" };
                Err(Fault::new(
                    tok.col,
                    format!(
                        "function `{}` takes {expected} argument{plural}, found {}",
                        tok.text,
                        args.len()
                    ),
                ))
            }
        }
    }

    /// `x` just taken (`tok`): either bare (m = 1) or indexed by an integer literal.
    fn state(&mut self, tok: &Token) -> Result<u32, Fault> {
        let m = self.scope.m;
        if self.peek().tok != Tok::LBracket {
            if m == 1 {
                return Ok(self.push(Ast::X(0)));
            }
            let message = if m == 0 {
                "`x` cannot be used: the state has dimension 0".into()
            } else {
                format!(
                    "`x` needs an index such as `x[0]`: the state has dimension {m} (x[0] .. x[{}])",
                    m - 1
                )
            };
            return Err(Fault::new(tok.col, message));
        }
        let open = self.peek().clone();
        self.advance();
        let index = self.peek().clone();
        let j = match index.tok {
            Tok::Num(_) if index.text.bytes().all(|b| b.is_ascii_digit()) => {
                index.text.parse::<usize>().unwrap_or(usize::MAX)
            }
            Tok::End => return Err(unclosed_bracket(&open)),
            _ => {
                return Err(Fault::new(
                    index.col,
                    "the index of `x` must be a non-negative integer literal".into(),
                ));
            }
        };
        self.advance();
        let next = self.peek();
        match next.tok {
            Tok::RBracket => self.advance(),
            Tok::End => return Err(unclosed_bracket(&open)),
            _ => return Err(unexpected(next, "`]`")),
        }
        if j >= m {
            let message = if m == 1 {
                "`x` is a scalar (state dimension 1): only `x[0]` may be indexed".into()
            } else {
                format!(
                    "index {} of `x` is out of range for state dimension {m}",
                    index.text
                )
            };
            return Err(Fault::new(index.col, message));
        }
        Ok(self.push(Ast::X(j as u32)))
    }
}

fn unclosed_paren(open: &Token) -> Fault {
    Fault::new(
        open.col,
        "unbalanced parentheses: this `(` is never closed".into(),
    )
}

fn unclosed_bracket(open: &Token) -> Fault {
    Fault::new(
        open.col,
        "unbalanced brackets: this `[` is never closed".into(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse_m(src: &str, m: usize) -> Result<Parsed, Fault> {
        let defs = HashMap::from([(String::from("u0"), 0)]);
        parse(src, &Scope { m, defs: &defs })
    }

    fn err(src: &str, m: usize) -> (usize, String) {
        let f = parse_m(src, m).unwrap_err();
        (f.column, f.message)
    }

    #[test]
    fn children_precede_parents() {
        let p = parse_m("-(2 + x) * sin(t)^u0", 1).unwrap();
        assert_eq!(p.root as usize, p.nodes.len() - 1);
        for (i, node) in p.nodes.iter().enumerate() {
            match *node {
                Ast::Un(_, a) => assert!((a as usize) < i),
                Ast::Bin(_, a, b) => assert!((a as usize) < i && (b as usize) < i),
                _ => {}
            }
        }
        assert_eq!(p.refs, [(0, 19)]);
    }

    #[test]
    fn power_binds_tighter_than_unary_minus() {
        let p = parse_m("-2^2", 1).unwrap();
        assert_eq!(
            p.nodes,
            [
                Ast::Const(2.0),
                Ast::Const(2.0),
                Ast::Bin(F2::Pow, 0, 1),
                Ast::Un(F1::Neg, 2)
            ]
        );
    }

    #[test]
    fn faults() {
        assert_eq!(err("", 1).0, 1);
        assert_eq!(err("1 +", 1).0, 4);
        assert!(err("1 +", 1).1.contains("unexpected end"));
        assert_eq!(err("sin(x", 1).0, 4);
        assert_eq!(err("(1+2))", 1).0, 6);
        assert_eq!(err("x[0", 2).0, 2);
        assert_eq!(err("x[t]", 2).0, 3);
        assert_eq!(err("x[1]", 1).0, 3);
        assert_eq!(err("x", 3).0, 1);
        assert_eq!(err("x", 0).0, 1);
        assert_eq!(err("u0(1)", 1).1, "`u0` is not a function");
        assert_eq!(err("f(1)", 1).1, "unknown function `f`");
        assert_eq!(err("sin + 1", 1).0, 1);
        assert_eq!(err("2 3", 1).0, 3);
    }
}
