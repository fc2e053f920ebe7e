//! The formulas of fuzzylite's `Function` terms: a small, sandboxed arithmetic language.
//!
//! A formula is parsed once, when its system is compiled, into a postfix program over
//! numbers, the system's variables (inputs, outputs) and `x` (the term's argument: a rule's
//! activation for a Takagi-Sugeno output), with `+ - * / % ^`, unary minus and the usual
//! one-argument functions plus `pow`, `atan2`, `fmod`, `min`, `max`. Nothing else: no
//! assignment, loops, calls out or unbounded recursion (formulas are at most
//! [`MAX_FORMULA`] characters and [`crate::MAX_NESTING`] parentheses deep). Evaluation uses a
//! stack sized at compile time and allocates nothing. Hand-written: the crates that evaluate
//! expressions (`meval`, `evalexpr`) allocate per evaluation or bring a much larger language.

/// Longest formula accepted, in characters.
pub const MAX_FORMULA: usize = 1000;

/// One step of a compiled formula.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Step {
    /// Push a number.
    Number(f64),
    /// Push input `i`'s value.
    Input(u32),
    /// Push output `o`'s current value.
    Output(u32),
    /// Push the argument `x`.
    X,
    /// Negate the top.
    Neg,
    /// Replace the two top values by their combination.
    Binary(Binary),
    /// Replace the top by a function of it.
    Unary(Unary),
}

/// A two-argument operation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Binary {
    /// `+`.
    Add,
    /// `-`.
    Sub,
    /// `*`.
    Mul,
    /// `/`.
    Div,
    /// `%` and `fmod`.
    Rem,
    /// `^` and `pow`.
    Pow,
    /// `atan2(y, x)`.
    Atan2,
    /// `min`.
    Min,
    /// `max`.
    Max,
}

/// A one-argument function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unary {
    /// `sin`.
    Sin,
    /// `cos`.
    Cos,
    /// `tan`.
    Tan,
    /// `asin`.
    Asin,
    /// `acos`.
    Acos,
    /// `atan`.
    Atan,
    /// `sinh`.
    Sinh,
    /// `cosh`.
    Cosh,
    /// `tanh`.
    Tanh,
    /// `exp`.
    Exp,
    /// `log` (natural).
    Ln,
    /// `log10`.
    Log10,
    /// `sqrt`.
    Sqrt,
    /// `fabs` and `abs`.
    Abs,
    /// `floor`.
    Floor,
    /// `ceil`.
    Ceil,
    /// `round`.
    Round,
}

const UNARY: [(&str, Unary); 18] = [
    ("sin", Unary::Sin),
    ("cos", Unary::Cos),
    ("tan", Unary::Tan),
    ("asin", Unary::Asin),
    ("acos", Unary::Acos),
    ("atan", Unary::Atan),
    ("sinh", Unary::Sinh),
    ("cosh", Unary::Cosh),
    ("tanh", Unary::Tanh),
    ("exp", Unary::Exp),
    ("log", Unary::Ln),
    ("log10", Unary::Log10),
    ("sqrt", Unary::Sqrt),
    ("fabs", Unary::Abs),
    ("abs", Unary::Abs),
    ("floor", Unary::Floor),
    ("ceil", Unary::Ceil),
    ("round", Unary::Round),
];

const BINARY: [(&str, Binary); 5] = [
    ("pow", Binary::Pow),
    ("atan2", Binary::Atan2),
    ("fmod", Binary::Rem),
    ("min", Binary::Min),
    ("max", Binary::Max),
];

/// A compiled formula: its postfix steps and the stack depth they need.
#[derive(Debug, Clone, PartialEq)]
pub struct Formula {
    steps: Vec<Step>,
    depth: usize,
}

#[derive(Debug, Clone, PartialEq)]
enum Token {
    Num(f64),
    Name(String),
    Op(char),
    Open,
    Close,
    Comma,
}

fn tokens(text: &str) -> Result<Vec<Token>, String> {
    let mut out = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len()
                && (chars[i].is_ascii_digit()
                    || chars[i] == '.'
                    || ((chars[i] == 'e' || chars[i] == 'E')
                        && i + 1 < chars.len()
                        && (chars[i + 1].is_ascii_digit()
                            || chars[i + 1] == '-'
                            || chars[i + 1] == '+')))
            {
                if chars[i] == 'e' || chars[i] == 'E' {
                    i += 1;
                }
                i += 1;
            }
            let s: String = chars[start..i].iter().collect();
            out.push(Token::Num(
                s.parse().map_err(|_| format!("'{s}' is not a number"))?,
            ));
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len()
                && (chars[i].is_alphanumeric() || chars[i] == '_' || chars[i] == '.')
            {
                i += 1;
            }
            out.push(Token::Name(chars[start..i].iter().collect()));
        } else {
            out.push(match c {
                '+' | '-' | '*' | '/' | '%' | '^' => Token::Op(c),
                '(' => Token::Open,
                ')' => Token::Close,
                ',' => Token::Comma,
                other => return Err(format!("unexpected '{other}'")),
            });
            i += 1;
        }
    }
    Ok(out)
}

struct Parser<'a> {
    tokens: Vec<Token>,
    at: usize,
    steps: Vec<Step>,
    depth: usize,
    nesting: usize,
    inputs: &'a [&'a str],
    outputs: &'a [&'a str],
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.at)
    }

    fn push(&mut self, s: Step, height: &mut usize) {
        match s {
            Step::Number(_) | Step::Input(_) | Step::Output(_) | Step::X => *height += 1,
            Step::Binary(_) => *height -= 1,
            Step::Neg | Step::Unary(_) => {}
        }
        self.depth = self.depth.max(*height);
        self.steps.push(s);
    }

    // sum := product (('+' | '-') product)*
    fn sum(&mut self, h: &mut usize) -> Result<(), String> {
        self.product(h)?;
        while let Some(Token::Op(c @ ('+' | '-'))) = self.peek().cloned() {
            self.at += 1;
            self.product(h)?;
            self.push(
                Step::Binary(if c == '+' { Binary::Add } else { Binary::Sub }),
                h,
            );
        }
        Ok(())
    }

    // product := unary (('*' | '/' | '%') unary)*
    fn product(&mut self, h: &mut usize) -> Result<(), String> {
        self.unary(h)?;
        while let Some(Token::Op(c @ ('*' | '/' | '%'))) = self.peek().cloned() {
            self.at += 1;
            self.unary(h)?;
            let op = match c {
                '*' => Binary::Mul,
                '/' => Binary::Div,
                _ => Binary::Rem,
            };
            self.push(Step::Binary(op), h);
        }
        Ok(())
    }

    // unary := '-' unary | '+' unary | power
    fn unary(&mut self, h: &mut usize) -> Result<(), String> {
        match self.peek() {
            Some(Token::Op('-')) => {
                self.at += 1;
                self.enter()?;
                self.unary(h)?;
                self.nesting -= 1;
                self.push(Step::Neg, h);
                Ok(())
            }
            Some(Token::Op('+')) => {
                self.at += 1;
                self.enter()?;
                self.unary(h)?;
                self.nesting -= 1;
                Ok(())
            }
            _ => self.power(h),
        }
    }

    // power := atom ('^' unary)?   (right-associative)
    fn power(&mut self, h: &mut usize) -> Result<(), String> {
        self.atom(h)?;
        if let Some(Token::Op('^')) = self.peek() {
            self.at += 1;
            self.enter()?;
            self.unary(h)?;
            self.nesting -= 1;
            self.push(Step::Binary(Binary::Pow), h);
        }
        Ok(())
    }

    fn enter(&mut self) -> Result<(), String> {
        self.nesting += 1;
        if self.nesting > crate::MAX_NESTING {
            Err(format!("nested deeper than {}", crate::MAX_NESTING))
        } else {
            Ok(())
        }
    }

    fn expect_close(&mut self) -> Result<(), String> {
        match self.peek() {
            Some(Token::Close) => {
                self.at += 1;
                Ok(())
            }
            _ => Err("expected ')'".into()),
        }
    }

    fn atom(&mut self, h: &mut usize) -> Result<(), String> {
        let t = self.peek().cloned().ok_or("unexpected end of formula")?;
        self.at += 1;
        match t {
            Token::Num(v) => self.push(Step::Number(v), h),
            Token::Open => {
                self.enter()?;
                self.sum(h)?;
                self.nesting -= 1;
                self.expect_close()?;
            }
            Token::Name(name) => {
                if let Some(Token::Open) = self.peek() {
                    self.at += 1;
                    self.enter()?;
                    if let Some(&(_, f)) = UNARY.iter().find(|(n, _)| *n == name) {
                        self.sum(h)?;
                        self.expect_close()?;
                        self.push(Step::Unary(f), h);
                    } else if let Some(&(_, f)) = BINARY.iter().find(|(n, _)| *n == name) {
                        self.sum(h)?;
                        if self.peek() != Some(&Token::Comma) {
                            return Err(format!("{name} takes two arguments"));
                        }
                        self.at += 1;
                        self.sum(h)?;
                        self.expect_close()?;
                        self.push(Step::Binary(f), h);
                    } else {
                        return Err(format!("unknown function '{name}'"));
                    }
                    self.nesting -= 1;
                } else if let Some(i) = self.inputs.iter().position(|n| *n == name) {
                    self.push(Step::Input(i as u32), h);
                } else if let Some(o) = self.outputs.iter().position(|n| *n == name) {
                    self.push(Step::Output(o as u32), h);
                } else if name == "x" {
                    self.push(Step::X, h);
                } else if name == "pi" {
                    self.push(Step::Number(std::f64::consts::PI), h);
                } else if name == "e" {
                    self.push(Step::Number(std::f64::consts::E), h);
                } else {
                    return Err(format!("unknown variable '{name}'"));
                }
            }
            other => return Err(format!("unexpected {other:?}")),
        }
        Ok(())
    }
}

impl Formula {
    /// Compiles `text` over variables named `inputs` and `outputs` (and `x`, `pi`, `e`).
    ///
    /// # Errors
    /// A sentence naming what is not understood.
    pub fn compile(text: &str, inputs: &[&str], outputs: &[&str]) -> Result<Self, String> {
        if text.chars().count() > MAX_FORMULA {
            return Err(format!("a formula is at most {MAX_FORMULA} characters"));
        }
        let mut p = Parser {
            tokens: tokens(text)?,
            at: 0,
            steps: Vec::new(),
            depth: 0,
            nesting: 0,
            inputs,
            outputs,
        };
        let mut height = 0;
        p.sum(&mut height)?;
        if p.at != p.tokens.len() {
            return Err(format!("unexpected {:?} after the formula", p.tokens[p.at]));
        }
        Ok(Self {
            steps: p.steps,
            depth: p.depth.max(1),
        })
    }

    /// The stack depth evaluation needs.
    #[must_use]
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// The value at argument `x`, inputs and outputs; `stack` must hold [`Self::depth`]
    /// values (it is cleared, never grown past its capacity).
    #[must_use]
    pub fn eval(&self, x: f64, inputs: &[f64], outputs: &[f64], stack: &mut Vec<f64>) -> f64 {
        stack.clear();
        for s in &self.steps {
            match *s {
                Step::Number(v) => stack.push(v),
                Step::Input(i) => stack.push(inputs.get(i as usize).copied().unwrap_or(f64::NAN)),
                Step::Output(o) => stack.push(outputs.get(o as usize).copied().unwrap_or(f64::NAN)),
                Step::X => stack.push(x),
                Step::Neg => {
                    if let Some(v) = stack.last_mut() {
                        *v = -*v;
                    }
                }
                Step::Unary(f) => {
                    if let Some(v) = stack.last_mut() {
                        *v = match f {
                            Unary::Sin => v.sin(),
                            Unary::Cos => v.cos(),
                            Unary::Tan => v.tan(),
                            Unary::Asin => v.asin(),
                            Unary::Acos => v.acos(),
                            Unary::Atan => v.atan(),
                            Unary::Sinh => v.sinh(),
                            Unary::Cosh => v.cosh(),
                            Unary::Tanh => v.tanh(),
                            Unary::Exp => v.exp(),
                            Unary::Ln => v.ln(),
                            Unary::Log10 => v.log10(),
                            Unary::Sqrt => v.sqrt(),
                            Unary::Abs => v.abs(),
                            Unary::Floor => v.floor(),
                            Unary::Ceil => v.ceil(),
                            Unary::Round => v.round(),
                        };
                    }
                }
                Step::Binary(op) => {
                    let b = stack.pop().unwrap_or(f64::NAN);
                    if let Some(a) = stack.last_mut() {
                        *a = match op {
                            Binary::Add => *a + b,
                            Binary::Sub => *a - b,
                            Binary::Mul => *a * b,
                            Binary::Div => *a / b,
                            Binary::Rem => *a % b,
                            Binary::Pow => a.powf(b),
                            Binary::Atan2 => a.atan2(b),
                            Binary::Min => a.min(b),
                            Binary::Max => a.max(b),
                        };
                    }
                }
            }
        }
        stack.last().copied().unwrap_or(f64::NAN)
    }
}

#[cfg(test)]
mod tests {
    use super::Formula;

    fn eval(text: &str, x: f64, inputs: &[f64]) -> f64 {
        let f = Formula::compile(text, &["a", "b"], &["y"]).expect("compiles");
        let mut stack = Vec::with_capacity(f.depth());
        f.eval(x, inputs, &[7.0], &mut stack)
    }

    #[test]
    fn arithmetic_precedence_and_functions() {
        assert_eq!(eval("1 + 2 * 3", 0.0, &[]), 7.0);
        assert_eq!(eval("(1 + 2) * 3", 0.0, &[]), 9.0);
        assert_eq!(eval("2 ^ 3 ^ 2", 0.0, &[]), 512.0);
        assert_eq!(eval("-2 ^ 2", 0.0, &[]), -4.0);
        assert_eq!(eval("a * x - b", 2.0, &[3.0, 1.0]), 5.0);
        assert_eq!(eval("fabs(y - 10)", 0.0, &[]), 3.0);
        assert!((eval("sin(a)/a", 0.0, &[0.5, 0.0]) - 0.5f64.sin() / 0.5).abs() < 1e-15);
        assert_eq!(eval("pow(2, 10) + max(a, b)", 0.0, &[1.0, 4.0]), 1028.0);
        assert_eq!(eval("1.5e2 + 2E-1", 0.0, &[]), 150.2);
    }

    #[test]
    fn unknown_names_and_bad_syntax_are_refused() {
        let c = |t: &str| Formula::compile(t, &["a"], &[]).expect_err(t);
        assert_eq!(c("system(1)"), "unknown function 'system'");
        assert_eq!(c("a + q"), "unknown variable 'q'");
        assert_eq!(c("(a"), "expected ')'");
        assert_eq!(c("a $ 1"), "unexpected '$'");
        assert!(c(&"(".repeat(500)).contains("nested deeper"));
        assert!(c(&"a+".repeat(600)).contains("at most"));
    }
}
