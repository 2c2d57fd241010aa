//! Biological assemblies of mmCIF: `pdbx_struct_assembly_gen` rows with their operator
//! expressions, and the `pdbx_struct_oper_list` matrices they name.
//!
//! Expressions are parsed without expanding them (`(1-100000)` is one range, not 100,000
//! strings) and counted before a matrix is multiplied: one assembly expands to at most
//! [`MAX_ASSEMBLY_OPERATORS`] operators over all its rows, the whole file to at most
//! [`MAX_FILE_OPERATORS`]. An assembly that passes a cap, names a missing or malformed operator,
//! has a bad expression or a singular operator is not built: it is listed in
//! `Molecule::assembly_errors` with the reason, and refused only when it is asked for.

use std::collections::HashMap;

use glam::{Mat4, Vec4};

use super::super::{owned, Assembly, AssemblyPart};
use super::cif::{Block, Category};
use super::num;

/// Most operators one assembly may expand to, over all its rows (a virus capsid needs 60 to a
/// few thousand).
pub const MAX_ASSEMBLY_OPERATORS: usize = 100_000;
/// Most operators all the assemblies of one file may expand to together (each is 64 bytes,
/// held twice: 64 MB at the cap).
pub const MAX_FILE_OPERATORS: usize = 500_000;

/// One item of an expression factor: an operator id or an inclusive range of numeric ids.
#[derive(Clone, Debug, PartialEq)]
enum Item<'a> {
    Id(&'a str),
    Range(i64, i64),
}

fn factor_len(f: &[Item]) -> usize {
    f.iter().map(|i| if let Item::Range(a, b) = i { (b - a + 1) as usize } else { 1 }).sum()
}

/// The ids of a factor, in order.
fn factor_ids<'a>(f: &'a [Item<'a>]) -> impl Iterator<Item = std::borrow::Cow<'a, str>> + 'a {
    f.iter().flat_map(|i| -> Box<dyn Iterator<Item = std::borrow::Cow<'a, str>>> {
        match i {
            Item::Id(s) => Box::new(std::iter::once(std::borrow::Cow::Borrowed(*s))),
            Item::Range(a, b) => Box::new((*a..=*b).map(|v| std::borrow::Cow::Owned(v.to_string()))),
        }
    })
}

/// The factors of an expression without expanding its ranges (`e` has no whitespace).
fn parse_factors<'a>(expr: &str, e: &'a str) -> Result<Vec<Vec<Item<'a>>>, String> {
    let q = || super::super::quote_short(expr);
    if e.is_empty() {
        return Err("empty operator expression".into());
    }
    let groups: Vec<&str> = if e.contains('(') {
        let mut g = Vec::new();
        let mut rest = e;
        while !rest.is_empty() {
            let Some(inner) = rest.strip_prefix('(') else {
                return Err(format!("operator expression {}: expected '(' at {}", q(), super::super::quote_short(rest)));
            };
            let Some(close) = inner.find(')') else {
                return Err(format!("operator expression {}: '(' without ')'", q()));
            };
            g.push(&inner[..close]);
            rest = &inner[close + 1..];
        }
        g
    } else {
        vec![e]
    };
    let mut factors = Vec::with_capacity(groups.len());
    for g in groups {
        let mut items = Vec::new();
        for item in g.split(',') {
            if item.is_empty() {
                return Err(format!("operator expression {}: empty item", q()));
            }
            match item.split_once('-') {
                Some((a, b)) => {
                    let (a, b) = match (a.parse::<i64>(), b.parse::<i64>()) {
                        (Ok(a), Ok(b)) if a <= b => (a, b),
                        _ => return Err(format!("operator expression {}: bad range {}", q(), super::super::quote_short(item))),
                    };
                    if b - a >= MAX_ASSEMBLY_OPERATORS as i64 {
                        return Err(format!("operator expression {}: range {} is longer than {MAX_ASSEMBLY_OPERATORS}", q(), super::super::quote_short(item)));
                    }
                    items.push(Item::Range(a, b));
                }
                None => items.push(Item::Id(item)),
            }
        }
        factors.push(items);
    }
    Ok(factors)
}

/// Parses an operator expression (`1`, `1,2,5`, `(1-60)`, `(1-5)(6-10)`, `(X0)(1-10,21-25)`)
/// into its factors, each a list of operator ids; refuses one that expands to more than
/// [`MAX_ASSEMBLY_OPERATORS`] operators (before expanding it).
pub fn parse_oper_expression(expr: &str) -> Result<Vec<Vec<String>>, String> {
    let e: String = expr.chars().filter(|c| !c.is_whitespace()).collect();
    let factors = parse_factors(expr, &e)?;
    let total = factors.iter().fold(1usize, |t, f| t.saturating_mul(factor_len(f)));
    if total > MAX_ASSEMBLY_OPERATORS {
        return Err(format!("operator expression {} expands to {total} operators, more than {MAX_ASSEMBLY_OPERATORS}", super::super::quote_short(expr)));
    }
    Ok(factors.iter().map(|f| factor_ids(f).map(|s| s.into_owned()).collect()).collect())
}

/// The operators of `pdbx_struct_oper_list` by id: a matrix, or why it cannot be used.
fn operator_table<'a>(ops: &Category<'a>) -> HashMap<&'a [u8], Result<Mat4, String>> {
    let id_col = ops.column("id");
    let mut mcols = [[None; 4]; 3];
    for (i, row) in mcols.iter_mut().enumerate() {
        for (j, c) in row.iter_mut().enumerate() {
            *c = if j < 3 { ops.column(&format!("matrix[{}][{}]", i + 1, j + 1)) } else { ops.column(&format!("vector[{}]", i + 1)) };
        }
    }
    let mut table = HashMap::new();
    'rows: for r in 0..ops.rows() {
        let Some(id) = ops.str(r, id_col) else { continue };
        let mut m = [[0.0f32; 4]; 3];
        for i in 0..3 {
            for j in 0..4 {
                match num(ops.str(r, mcols[i][j])) {
                    Some(v) => m[i][j] = v,
                    None => {
                        let item = if j < 3 { format!("matrix[{}][{}]", i + 1, j + 1) } else { format!("vector[{}]", i + 1) };
                        table.insert(id, Err(format!("_pdbx_struct_oper_list {}: {item} is missing or not a number", quote_bytes(id))));
                        continue 'rows;
                    }
                }
            }
        }
        let col = |j: usize| Vec4::new(m[0][j], m[1][j], m[2][j], if j == 3 { 1.0 } else { 0.0 });
        let mat = Mat4::from_cols(col(0), col(1), col(2), col(3));
        let entry = match super::super::operator_problem(&mat) {
            Some(why) => Err(format!("_pdbx_struct_oper_list operator {} {why}", quote_bytes(id))),
            None => Ok(mat),
        };
        table.insert(id, entry);
    }
    table
}

fn quote_bytes(b: &[u8]) -> String {
    super::super::quote_short(&String::from_utf8_lossy(b))
}

/// Assemblies from `pdbx_struct_assembly_gen` and `pdbx_struct_oper_list`; `chain_of` maps label
/// asym ids to author chain ids. Returns the assemblies that can be built and the (id, reason)
/// of those that cannot (see the module docs).
pub(super) fn assemblies(block: &Block, chain_of: &HashMap<&[u8], &[u8]>) -> (Vec<Assembly>, Vec<(String, String)>) {
    let (Some(gen), Some(ops)) = (block.category("pdbx_struct_assembly_gen"), block.category("pdbx_struct_oper_list")) else {
        return (Vec::new(), Vec::new());
    };
    let matrices = operator_table(ops);
    let (aid, expr, asyms) = (gen.column("assembly_id"), gen.column("oper_expression"), gen.column("asym_id_list"));
    let mut out: Vec<Assembly> = Vec::new();
    let mut errors: Vec<(String, String)> = Vec::new();
    let mut file_total = 0usize;
    for r in 0..gen.rows() {
        let id = owned(gen.str(r, aid).unwrap_or(b"1"));
        if errors.iter().any(|(a, _)| *a == id) {
            continue;
        }
        let idx = match out.iter().position(|x| x.id == id) {
            Some(i) => i,
            None => {
                out.push(Assembly { id: id.clone(), ..Default::default() });
                out.len() - 1
            }
        };
        let expr_text = String::from_utf8_lossy(gen.str(r, expr).unwrap_or(b"")).into_owned();
        match assembly_row(&expr_text, &matrices, out[idx].operators.len(), file_total) {
            Err(why) => {
                file_total -= out[idx].operators.len();
                errors.push((id, format!("pdbx_struct_assembly_gen row {}: {why}", r + 1)));
                out.remove(idx);
            }
            Ok(mats) => {
                file_total += mats.len();
                let mut chains: Vec<String> = Vec::new();
                for a in gen.str(r, asyms).unwrap_or(b"").split(|&c| c == b',').map(<[u8]>::trim_ascii).filter(|a| !a.is_empty()) {
                    let ch = owned(chain_of.get(a).copied().unwrap_or(a));
                    if !chains.contains(&ch) {
                        chains.push(ch);
                    }
                }
                let asm = &mut out[idx];
                asm.operators.extend_from_slice(&mats);
                asm.parts.push(AssemblyPart { chains, operators: mats });
            }
        }
    }
    (out, errors)
}

/// The operators of one `pdbx_struct_assembly_gen` row, counted against the caps before any
/// matrix is multiplied (`so_far`: the assembly's operators from earlier rows; `file_total`:
/// every assembly's).
fn assembly_row(expr: &str, matrices: &HashMap<&[u8], Result<Mat4, String>>, so_far: usize, file_total: usize) -> Result<Vec<Mat4>, String> {
    let e: String = expr.chars().filter(|c| !c.is_whitespace()).collect();
    let factors = parse_factors(expr, &e)?;
    let count = factors.iter().fold(1usize, |t, f| t.saturating_mul(factor_len(f)));
    if so_far.saturating_add(count) > MAX_ASSEMBLY_OPERATORS {
        return Err(format!(
            "operator expression {} brings the assembly to {} operators, more than {MAX_ASSEMBLY_OPERATORS}",
            super::super::quote_short(expr),
            so_far.saturating_add(count)
        ));
    }
    if file_total.saturating_add(count) > MAX_FILE_OPERATORS {
        return Err(format!(
            "operator expression {} brings the file's assemblies to {} operators in all, more than {MAX_FILE_OPERATORS}",
            super::super::quote_short(expr),
            file_total.saturating_add(count)
        ));
    }
    let mut mats = vec![Mat4::IDENTITY];
    for f in &factors {
        let mut fm = Vec::with_capacity(factor_len(f));
        for k in factor_ids(f) {
            match matrices.get(k.as_bytes()) {
                Some(Ok(m)) => fm.push(*m),
                Some(Err(why)) => return Err(why.clone()),
                None => return Err(format!("operator {} is not in _pdbx_struct_oper_list", super::super::quote_short(&k))),
            }
        }
        mats = mats.iter().flat_map(|&a| fm.iter().map(move |&b| a * b)).collect();
    }
    Ok(mats)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operator_expressions() {
        assert_eq!(parse_oper_expression("1").unwrap(), vec![vec!["1"]]);
        assert_eq!(parse_oper_expression("1,2,5").unwrap(), vec![vec!["1", "2", "5"]]);
        assert_eq!(parse_oper_expression("(1-3)").unwrap(), vec![vec!["1", "2", "3"]]);
        assert_eq!(parse_oper_expression("(1-2)(3,P)").unwrap(), vec![vec!["1", "2"], vec!["3", "P"]]);
        assert_eq!(parse_oper_expression("(X0)(1-2,5)").unwrap(), vec![vec!["X0"], vec!["1", "2", "5"]]);
        assert_eq!(parse_oper_expression(" ( 1 - 2 ) ").unwrap(), vec![vec!["1", "2"]]);
        for bad in ["", "(1-2", "1-", "3-1", "(1,,2)", "1(2)", "(1-99999999999)"] {
            assert!(parse_oper_expression(bad).is_err(), "{bad:?}");
        }
    }
}
