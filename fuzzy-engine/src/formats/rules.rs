//! The rule sentence shared by FLL and FCL:
//! `if A is [hedges] T [and|or ...] then O is T [and ...] [with w]`, with parentheses, `and`
//! binding tighter than `or`, keywords case-insensitive.
//!
//! The parser descends once per parenthesis, so it counts them and refuses a rule nested
//! deeper than [`MAX_NESTING`] before the descent could exhaust the stack; hedge chains and
//! and/or groups count towards the same limit, which validation applies again to
//! conditions that come from RON or from code.

use crate::system::{Antecedent, Hedge, Rule, System, MAX_NESTING};

fn is_kw(token: &str, kw: &str) -> bool {
    token.eq_ignore_ascii_case(kw)
}

/// Why a rule sentence was refused, and where in the sentence when one token is to blame.
#[derive(Debug)]
pub(crate) struct RuleError {
    /// What is wrong.
    pub(crate) message: String,
    /// Byte offset of the offending token in the sentence.
    pub(crate) at: Option<usize>,
}

impl From<String> for RuleError {
    fn from(message: String) -> Self {
        Self { message, at: None }
    }
}

impl From<&str> for RuleError {
    fn from(message: &str) -> Self {
        message.to_string().into()
    }
}

/// The 1-based column of byte `at` of `sentence` in `line`, when the sentence is a slice of
/// the line as written; 1 otherwise (a statement that spans lines).
pub(crate) fn column_in(line: &str, sentence: &str, at: Option<usize>) -> usize {
    let Some(at) = at else { return 1 };
    let Some(start) = line.find(sentence) else {
        return 1;
    };
    line.get(..start + at)
        .map_or(1, |before| before.chars().count() + 1)
}

/// The words of a rule, each with its byte offset: parentheses are tokens of their own.
fn tokens(text: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut word: Option<usize> = None;
    for (i, c) in text.char_indices() {
        if c.is_whitespace() || c == '(' || c == ')' {
            if let Some(s) = word.take() {
                out.push((s, &text[s..i]));
            }
            if c != '(' && c != ')' {
                continue;
            }
            out.push((i, &text[i..i + 1]));
        } else if word.is_none() {
            word = Some(i);
        }
    }
    if let Some(s) = word {
        out.push((s, &text[s..]));
    }
    out
}

struct Parser<'a, 't> {
    tokens: &'t [(usize, &'t str)],
    at: usize,
    /// Parentheses open at the current token.
    open: usize,
    system: &'a System,
}

fn find_terms<'s>(system: &'s System, var: &str) -> Option<(&'s [crate::system::Term], bool)> {
    if let Some(v) = system.inputs.iter().find(|v| v.name == var) {
        return Some((&v.terms, true));
    }
    system
        .outputs
        .iter()
        .find(|v| v.name == var)
        .map(|v| (v.terms.as_slice(), false))
}

/// An error at a token.
fn at(offset: usize, message: String) -> RuleError {
    RuleError {
        message,
        at: Some(offset),
    }
}

impl Parser<'_, '_> {
    fn peek(&self) -> Option<&str> {
        self.tokens.get(self.at).map(|t| t.1)
    }

    /// Byte offset of the current token (the sentence's end past the last).
    fn offset(&self) -> Option<usize> {
        self.tokens.get(self.at).map(|t| t.0)
    }

    fn next(&mut self) -> Option<String> {
        let t = self.tokens.get(self.at).map(|t| t.1.to_string());
        self.at += 1;
        t
    }

    fn expect(&mut self, kw: &str) -> Result<(), RuleError> {
        match self.next() {
            Some(t) if is_kw(&t, kw) => Ok(()),
            Some(t) => Err(format!("expected '{kw}', found '{t}'").into()),
            None => Err(format!("expected '{kw}' at the end of the rule").into()),
        }
    }

    /// `items` joined by `make` when there are several, with the nesting of the result;
    /// refused past [`MAX_NESTING`], pointing at the group's first token.
    fn group(
        mut items: Vec<(Antecedent, usize)>,
        start: Option<usize>,
        make: fn(Vec<Antecedent>) -> Antecedent,
    ) -> Result<(Antecedent, usize), RuleError> {
        if items.len() == 1 {
            if let Some(one) = items.pop() {
                return Ok(one);
            }
        }
        let depth = 1 + items.iter().map(|i| i.1).max().unwrap_or(0);
        if depth > MAX_NESTING {
            return Err(RuleError {
                message: format!("the condition is nested deeper than {MAX_NESTING} levels"),
                at: start,
            });
        }
        Ok((make(items.into_iter().map(|i| i.0).collect()), depth))
    }

    /// A disjunction, with its nesting depth (a proposition is 0).
    fn or(&mut self) -> Result<(Antecedent, usize), RuleError> {
        let start = self.offset();
        let mut items = vec![self.and()?];
        while self.peek().is_some_and(|t| is_kw(t, "or")) {
            self.at += 1;
            items.push(self.and()?);
        }
        Self::group(items, start, Antecedent::Or)
    }

    fn and(&mut self) -> Result<(Antecedent, usize), RuleError> {
        let start = self.offset();
        let mut items = vec![self.factor()?];
        while self.peek().is_some_and(|t| is_kw(t, "and")) {
            self.at += 1;
            items.push(self.factor()?);
        }
        Self::group(items, start, Antecedent::And)
    }

    fn factor(&mut self) -> Result<(Antecedent, usize), RuleError> {
        if self.peek() == Some("(") {
            // Each parenthesis is one more descent: counted before it is made.
            if self.open >= MAX_NESTING {
                return Err(at(
                    self.tokens[self.at].0,
                    format!("parentheses nested deeper than {MAX_NESTING} levels"),
                ));
            }
            self.at += 1;
            self.open += 1;
            let inner = self.or()?;
            self.expect(")")?;
            self.open -= 1;
            return Ok(inner);
        }
        let var = self
            .next()
            .ok_or("expected a proposition 'variable is term'")?;
        let (terms, _) = find_terms(self.system, &var)
            .ok_or_else(|| format!("unknown variable '{var}' in the antecedent"))?;
        self.expect("is")?;
        let mut hedges = Vec::new();
        loop {
            let offset = self.offset();
            let t = self
                .next()
                .ok_or_else(|| format!("expected a term of '{var}' after 'is'"))?;
            let hedge = match t.to_ascii_lowercase().as_str() {
                "not" => Some(None),
                "very" => Some(Some(Hedge::Very)),
                "somewhat" => Some(Some(Hedge::Somewhat)),
                "extremely" => Some(Some(Hedge::Extremely)),
                "seldom" => Some(Some(Hedge::Seldom)),
                "any" => {
                    // fuzzylite: the hedges before `any` apply to its 1 (`not any` is 0).
                    let depth = hedges.len();
                    let mut a = Antecedent::Any(var);
                    for h in hedges.into_iter().rev() {
                        a = match h {
                            None => Antecedent::Not(Box::new(a)),
                            Some(h) => Antecedent::Hedge(h, Box::new(a)),
                        };
                    }
                    return Ok((a, depth));
                }
                _ => None,
            };
            match hedge {
                Some(h) => {
                    // Each hedge wraps the proposition once more: a long chain is a deep tree.
                    if hedges.len() >= MAX_NESTING {
                        return Err(RuleError {
                            message: format!(
                                "hedges on '{var}' nested deeper than {MAX_NESTING} levels"
                            ),
                            at: offset,
                        });
                    }
                    hedges.push(h);
                }
                None => {
                    if !terms.iter().any(|term| term.name == t) {
                        let names: Vec<&str> = terms.iter().map(|t| t.name.as_str()).collect();
                        return Err(format!(
                            "unknown term '{t}' of '{var}' (terms: {})",
                            names.join(", ")
                        )
                        .into());
                    }
                    let depth = hedges.len();
                    let mut a = Antecedent::Is(var, t);
                    // The hedge nearest the term applies first.
                    for h in hedges.into_iter().rev() {
                        a = match h {
                            None => Antecedent::Not(Box::new(a)),
                            Some(h) => Antecedent::Hedge(h, Box::new(a)),
                        };
                    }
                    return Ok((a, depth));
                }
            }
        }
    }
}

/// Parses one rule sentence against the variables of `system`.
pub(crate) fn parse_rule(text: &str, system: &System) -> Result<Rule, RuleError> {
    let tokens = tokens(text);
    let words: Vec<&str> = tokens.iter().map(|t| t.1).collect();
    if !words.first().is_some_and(|t| is_kw(t, "if")) {
        return Err(match words.first() {
            Some(t) => format!("expected 'if', found '{t}'"),
            None => "expected 'if' at the end of the rule".to_string(),
        }
        .into());
    }
    let then_at = words
        .iter()
        .position(|t| is_kw(t, "then"))
        .ok_or("a rule needs 'then'")?;
    // Only a `with` after `then` gives the weight; one before it is a misplaced word.
    let with_at = words
        .iter()
        .skip(then_at + 1)
        .position(|t| is_kw(t, "with"))
        .map(|k| k + then_at + 1);
    let antecedent = {
        let mut sub = Parser {
            tokens: tokens.get(1..then_at).unwrap_or(&[]),
            at: 0,
            open: 0,
            system,
        };
        let (a, _) = sub.or()?;
        if let Some(t) = sub.peek() {
            return Err(at(
                sub.tokens[sub.at].0,
                format!("unexpected '{t}' in the antecedent"),
            ));
        }
        a
    };
    let end = with_at.unwrap_or(words.len());
    let weight = match with_at {
        Some(w) => {
            let value = words.get(w + 1).ok_or("expected a weight after 'with'")?;
            if words.len() > w + 2 {
                return Err(format!("unexpected '{}' after the weight", words[w + 2]).into());
            }
            value
                .parse::<f64>()
                .map_err(|_| format!("'{value}' is not a weight"))?
        }
        None => 1.0,
    };
    let mut then = Vec::new();
    let mut then_hedges: Vec<Vec<Hedge>> = Vec::new();
    let cons = &words[then_at + 1..end];
    let mut k = 0;
    while k < cons.len() {
        let var = cons[k];
        if !cons.get(k + 1).is_some_and(|t| is_kw(t, "is")) {
            return Err(format!("expected 'is' after '{var}' in the consequent").into());
        }
        let mut hedges = Vec::new();
        let mut at = k + 2;
        while let Some(h) = cons.get(at).and_then(|w| consequent_hedge(w)) {
            hedges.push(h);
            at += 1;
        }
        let term = *cons
            .get(at)
            .ok_or_else(|| format!("expected a term of '{var}'"))?;
        match find_terms(system, var) {
            Some((terms, false)) => {
                if !terms.iter().any(|t| t.name == term) {
                    return Err(format!("unknown term '{term}' of output '{var}'").into());
                }
            }
            Some((_, true)) => {
                return Err(format!("'{var}' is an input; a consequent names an output").into())
            }
            None => return Err(format!("unknown output '{var}' in the consequent").into()),
        }
        then.push((var.to_string(), term.to_string()));
        then_hedges.push(hedges);
        k = at + 1;
        if k < cons.len() {
            if !is_kw(cons[k], "and") {
                return Err(
                    format!("expected 'and' between consequents, found '{}'", cons[k]).into(),
                );
            }
            k += 1;
        }
    }
    if then.is_empty() {
        return Err("a rule needs at least one consequent".into());
    }
    if then_hedges.iter().all(Vec::is_empty) {
        then_hedges.clear();
    }
    Ok(Rule {
        antecedent,
        then,
        weight,
        then_hedges,
    })
}

/// A rule antecedent written as FLL and FCL read it.
pub(crate) fn write_antecedent(a: &Antecedent, top: bool) -> Result<String, String> {
    if let Some((v, words, t)) = a.proposition() {
        return Ok(if words.is_empty() {
            format!("{v} is {t}")
        } else {
            format!("{v} is {} {t}", words.join(" "))
        });
    }
    let group = |items: &[Antecedent], op: &str| -> Result<String, String> {
        let parts: Result<Vec<String>, String> =
            items.iter().map(|i| write_antecedent(i, false)).collect();
        let s = parts?.join(&format!(" {op} "));
        Ok(if top || items.len() < 2 {
            s
        } else {
            format!("({s})")
        })
    };
    match a {
        Antecedent::Any(v) => Ok(format!("{v} is any")),
        Antecedent::And(items) => group(items, "and"),
        Antecedent::Or(items) => group(items, "or"),
        Antecedent::Not(_) | Antecedent::Hedge(..) => Err(format!(
            "a hedge or NOT over a compound condition ({}) has no FLL form",
            a.describe()
        )),
        Antecedent::Is(..) => Ok(a.describe()),
    }
}

/// The hedge a consequent word names (`very`, `somewhat`, `extremely`, `seldom`).
fn consequent_hedge(word: &str) -> Option<Hedge> {
    [
        ("very", Hedge::Very),
        ("somewhat", Hedge::Somewhat),
        ("extremely", Hedge::Extremely),
        ("seldom", Hedge::Seldom),
        ("not", Hedge::Not),
        ("any", Hedge::Any),
    ]
    .into_iter()
    .find(|(w, _)| is_kw(word, w))
    .map(|(_, h)| h)
}
