//! The rule sentence shared by FLL and FCL:
//! `if A is [hedges] T [and|or ...] then O is T [and ...] [with w]`, with parentheses, `and`
//! binding tighter than `or`, keywords case-insensitive.

use crate::system::{Antecedent, Hedge, Rule, System};

fn is_kw(token: &str, kw: &str) -> bool {
    token.eq_ignore_ascii_case(kw)
}

fn tokens(text: &str) -> Vec<String> {
    text.replace('(', " ( ")
        .replace(')', " ) ")
        .split_whitespace()
        .map(str::to_string)
        .collect()
}

struct Parser<'a> {
    tokens: Vec<String>,
    at: usize,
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

impl Parser<'_> {
    fn peek(&self) -> Option<&str> {
        self.tokens.get(self.at).map(String::as_str)
    }

    fn next(&mut self) -> Option<String> {
        let t = self.tokens.get(self.at).cloned();
        self.at += 1;
        t
    }

    fn expect(&mut self, kw: &str) -> Result<(), String> {
        match self.next() {
            Some(t) if is_kw(&t, kw) => Ok(()),
            Some(t) => Err(format!("expected '{kw}', found '{t}'")),
            None => Err(format!("expected '{kw}' at the end of the rule")),
        }
    }

    fn or(&mut self) -> Result<Antecedent, String> {
        let mut items = vec![self.and()?];
        while self.peek().is_some_and(|t| is_kw(t, "or")) {
            self.at += 1;
            items.push(self.and()?);
        }
        Ok(if items.len() == 1 {
            items.remove(0)
        } else {
            Antecedent::Or(items)
        })
    }

    fn and(&mut self) -> Result<Antecedent, String> {
        let mut items = vec![self.factor()?];
        while self.peek().is_some_and(|t| is_kw(t, "and")) {
            self.at += 1;
            items.push(self.factor()?);
        }
        Ok(if items.len() == 1 {
            items.remove(0)
        } else {
            Antecedent::And(items)
        })
    }

    fn factor(&mut self) -> Result<Antecedent, String> {
        if self.peek() == Some("(") {
            self.at += 1;
            let inner = self.or()?;
            self.expect(")")?;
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
                    if !hedges.is_empty() {
                        return Err(format!("'any' cannot follow other hedges ({var})"));
                    }
                    return Ok(Antecedent::Any(var));
                }
                _ => None,
            };
            match hedge {
                Some(h) => hedges.push(h),
                None => {
                    if !terms.iter().any(|term| term.name == t) {
                        let names: Vec<&str> = terms.iter().map(|t| t.name.as_str()).collect();
                        return Err(format!(
                            "unknown term '{t}' of '{var}' (terms: {})",
                            names.join(", ")
                        ));
                    }
                    let mut a = Antecedent::Is(var, t);
                    // The hedge nearest the term applies first.
                    for h in hedges.into_iter().rev() {
                        a = match h {
                            None => Antecedent::Not(Box::new(a)),
                            Some(h) => Antecedent::Hedge(h, Box::new(a)),
                        };
                    }
                    return Ok(a);
                }
            }
        }
    }
}

/// Parses one rule sentence against the variables of `system`.
pub(crate) fn parse_rule(text: &str, system: &System) -> Result<Rule, String> {
    let mut p = Parser {
        tokens: tokens(text),
        at: 0,
        system,
    };
    p.expect("if")?;
    let then_at = p
        .tokens
        .iter()
        .position(|t| is_kw(t, "then"))
        .ok_or("a rule needs 'then'")?;
    let with_at = p.tokens.iter().position(|t| is_kw(t, "with"));
    let antecedent = {
        let mut sub = Parser {
            tokens: p.tokens[1..then_at].to_vec(),
            at: 0,
            system,
        };
        let a = sub.or()?;
        if let Some(t) = sub.peek() {
            return Err(format!("unexpected '{t}' in the antecedent"));
        }
        a
    };
    let end = with_at.unwrap_or(p.tokens.len());
    let weight = match with_at {
        Some(w) => {
            let value = p
                .tokens
                .get(w + 1)
                .ok_or("expected a weight after 'with'")?;
            if p.tokens.len() > w + 2 {
                return Err(format!("unexpected '{}' after the weight", p.tokens[w + 2]));
            }
            value
                .parse::<f64>()
                .map_err(|_| format!("'{value}' is not a weight"))?
        }
        None => 1.0,
    };
    let mut then = Vec::new();
    let cons = &p.tokens[then_at + 1..end];
    let mut k = 0;
    while k < cons.len() {
        let var = &cons[k];
        if !cons.get(k + 1).is_some_and(|t| is_kw(t, "is")) {
            return Err(format!("expected 'is' after '{var}' in the consequent"));
        }
        let term = cons
            .get(k + 2)
            .ok_or_else(|| format!("expected a term of '{var}'"))?;
        if ["not", "very", "somewhat", "extremely", "seldom", "any"]
            .iter()
            .any(|h| is_kw(term, h))
        {
            return Err(format!(
                "hedged consequents ('{var} is {term} ...') are not supported"
            ));
        }
        match find_terms(system, var) {
            Some((terms, false)) => {
                if !terms.iter().any(|t| t.name == *term) {
                    return Err(format!("unknown term '{term}' of output '{var}'"));
                }
            }
            Some((_, true)) => {
                return Err(format!("'{var}' is an input; a consequent names an output"))
            }
            None => return Err(format!("unknown output '{var}' in the consequent")),
        }
        then.push((var.clone(), term.clone()));
        k += 3;
        if k < cons.len() {
            if !is_kw(&cons[k], "and") {
                return Err(format!(
                    "expected 'and' between consequents, found '{}'",
                    cons[k]
                ));
            }
            k += 1;
        }
    }
    if then.is_empty() {
        return Err("a rule needs at least one consequent".into());
    }
    Ok(Rule {
        antecedent,
        then,
        weight,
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
