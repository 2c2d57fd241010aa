//! Specialised shader modules: the branches that a pipeline's boolean override constants decide,
//! cut out of the naga module before the driver sees it.
//!
//! The megakernel's specialisations (`passes::primary::Specialisation`) are WGSL override
//! constants (`if HAS_BRICKS && ... { ... }`). A driver folds them only after it has inlined every
//! function into the entry point, and the megakernel's helpers are called from hundreds of places
//! (the volume texel fetch alone about 230 times, each with the bricked path behind
//! `HAS_BRICKS`), so a compiler that inlines first (Mesa's NIR, for lavapipe and most Linux
//! drivers) spends most of a pipeline's compile on code it then throws away: 7 to 10 s of NIR
//! work per variant on lavapipe, even for the specialisation that compiles out the most (surfaces
//! alone: 7.3 s, 0.6 s pruned; docs/performance.md). [`prune`] evaluates the conditions that the constants decide and keeps
//! only the taken branch, so the functions reached only through dead branches are gone when wgpu
//! compacts the module for the pipeline.
//!
//! What is folded: `if` conditions built from boolean override constants (their pipeline value,
//! else their default), boolean `const`s and literals with `!`, `&&` and `||` (naga lowers a
//! runtime `a && b` to a temporary set in an `if`; the temporaries' values are tracked through the
//! block, so `HAS_BRICKS && kind != 0u` folds to false). A taken branch that ends by returning,
//! breaking or continuing also drops the statements after it. Everything else stays as written, and
//! the override constants stay in the module (wgpu still substitutes them), so a pruned module
//! computes what the full one does for those values.

use std::collections::HashMap;

use naga::{BinaryOperator, Block, Expression, Handle, Literal, LocalVariable, Module, Statement, UnaryOperator};

/// A module with the branches that `constants` decide removed, and how many were.
pub struct Pruned {
    pub module: Module,
    /// `if` statements whose condition the constants decided (each replaced by its taken branch).
    pub folded: usize,
}

/// Prunes `module` for the override values `constants` (name, value; a boolean is 0.0 or 1.0, as
/// `wgpu::PipelineCompilationOptions::constants` takes them). Overrides not named keep their
/// default. Non-boolean overrides are left alone.
pub fn prune(module: &Module, constants: &[(&str, f64)]) -> Pruned {
    let mut m = module.clone();
    let bool_literal = |e: Handle<Expression>| match m.global_expressions[e] {
        Expression::Literal(Literal::Bool(b)) => Some(b),
        _ => None,
    };
    let overrides: HashMap<Handle<naga::Override>, bool> = m
        .overrides
        .iter()
        .filter(|(_, o)| matches!(m.types[o.ty].inner, naga::TypeInner::Scalar(naga::Scalar::BOOL)))
        .filter_map(|(h, o)| {
            let given = o.name.as_deref().and_then(|name| constants.iter().find(|(n, _)| *n == name)).map(|(_, v)| *v != 0.0);
            given.or_else(|| o.init.and_then(bool_literal)).map(|v| (h, v))
        })
        .collect();
    let consts: HashMap<Handle<naga::Constant>, bool> = m.constants.iter().filter_map(|(h, c)| bool_literal(c.init).map(|b| (h, b))).collect();
    let ctx = Ctx { overrides, consts };
    let mut folded = 0;
    let functions = m.functions.iter_mut().map(|(_, f)| f).chain(m.entry_points.iter_mut().map(|ep| &mut ep.function));
    for f in functions {
        let body = std::mem::take(&mut f.body);
        let mut walk = Walk { ctx: &ctx, exprs: &f.expressions, folded: 0 };
        f.body = walk.block(body, &mut Known::default()).0;
        folded += walk.folded;
        // `let` names whose definitions were cut would name expressions nothing evaluates.
        let mut defined = std::collections::HashSet::new();
        defined_in(&f.body, &mut defined);
        let exprs = &f.expressions;
        f.named_expressions.retain(|h, _| exprs[*h].needs_pre_emit() || defined.contains(h));
    }
    // Workgroup sizes given by overrides (`@workgroup_size(WG_X, WG_Y, 1)`) take the pipeline's
    // values here: naga's WGSL writer (which wgpu's WebGPU backend uses for a naga module) writes
    // the entry point's plain `workgroup_size`, which is 1 x 1 x 1 until the overrides are
    // resolved, so a pruned module handed to the browser ran one invocation per workgroup.
    let numeric: HashMap<Handle<naga::Override>, u32> = m
        .overrides
        .iter()
        .filter_map(|(h, o)| {
            let given = o.name.as_deref().and_then(|name| constants.iter().find(|(n, _)| *n == name)).map(|(_, v)| *v);
            let value = given.or_else(|| match o.init.map(|e| &m.global_expressions[e]) {
                Some(Expression::Literal(Literal::U32(v))) => Some(f64::from(*v)),
                Some(Expression::Literal(Literal::I32(v))) => Some(f64::from(*v)),
                _ => None,
            })?;
            (value >= 1.0 && value.fract() == 0.0 && value <= f64::from(u32::MAX)).then_some((h, value as u32))
        })
        .collect();
    for ep in &mut m.entry_points {
        let Some(sizes) = ep.workgroup_size_overrides else { continue };
        let resolved: Vec<Option<u32>> = sizes
            .iter()
            .enumerate()
            .map(|(i, e)| match e {
                None => Some(ep.workgroup_size[i]),
                Some(e) => match m.global_expressions[*e] {
                    Expression::Override(h) => numeric.get(&h).copied(),
                    Expression::Literal(Literal::U32(v)) => Some(v),
                    _ => None,
                },
            })
            .collect();
        if let [Some(x), Some(y), Some(z)] = resolved[..] {
            ep.workgroup_size = [x, y, z];
            ep.workgroup_size_overrides = None;
        }
    }
    // Drops the expressions of the cut branches (and nothing that is named: functions, globals,
    // overrides stay for wgpu's own compaction with the pipeline's constants).
    naga::compact::compact(&mut m, naga::compact::KeepUnused::Yes);
    Pruned { module: m, folded }
}

/// Calls `f` on every statement of `block` and of the blocks nested in it, outer first.
fn walk(block: &Block, f: &mut impl FnMut(&Statement)) {
    for s in block.iter() {
        f(s);
        match s {
            Statement::Block(b) => walk(b, f),
            Statement::If { accept, reject, .. } => {
                walk(accept, f);
                walk(reject, f);
            }
            Statement::Loop { body, continuing, .. } => {
                walk(body, f);
                walk(continuing, f);
            }
            Statement::Switch { cases, .. } => cases.iter().for_each(|c| walk(&c.body, f)),
            _ => {}
        }
    }
}

/// The functions `block` calls, once per call statement (nested blocks included): the counter
/// gate's inlined sizes and this module's tests count them.
pub fn callees(block: &Block, out: &mut Vec<Handle<naga::Function>>) {
    walk(block, &mut |s| {
        if let Statement::Call { function, .. } = s {
            out.push(*function);
        }
    });
}

/// The expressions `block` evaluates: those it emits and the results its statements define.
fn defined_in(block: &Block, out: &mut std::collections::HashSet<Handle<Expression>>) {
    walk(block, &mut |s| match s {
        Statement::Emit(range) => out.extend(range.clone()),
        Statement::Call { result: Some(r), .. } | Statement::Atomic { result: Some(r), .. } => {
            out.insert(*r);
        }
        Statement::WorkGroupUniformLoad { result, .. } | Statement::SubgroupBallot { result, .. } => {
            out.insert(*result);
        }
        Statement::SubgroupGather { result, .. } | Statement::SubgroupCollectiveOperation { result, .. } => {
            out.insert(*result);
        }
        _ => {}
    });
}

struct Ctx {
    overrides: HashMap<Handle<naga::Override>, bool>,
    consts: HashMap<Handle<naga::Constant>, bool>,
}

/// What is known at a point of a block: boolean locals' values (the `&&`/`||` temporaries) and
/// the values of loads of them emitted so far.
#[derive(Clone, Default)]
struct Known {
    vars: HashMap<Handle<LocalVariable>, bool>,
    loads: HashMap<Handle<Expression>, bool>,
}

struct Walk<'a> {
    ctx: &'a Ctx,
    exprs: &'a naga::Arena<Expression>,
    folded: usize,
}

impl Walk<'_> {
    fn eval(&self, e: Handle<Expression>, k: &Known) -> Option<bool> {
        if let Some(&b) = k.loads.get(&e) {
            return Some(b);
        }
        match self.exprs[e] {
            Expression::Literal(Literal::Bool(b)) => Some(b),
            Expression::Override(h) => self.ctx.overrides.get(&h).copied(),
            Expression::Constant(h) => self.ctx.consts.get(&h).copied(),
            Expression::Unary { op: UnaryOperator::LogicalNot, expr } => self.eval(expr, k).map(|b| !b),
            Expression::Binary { op: op @ (BinaryOperator::LogicalAnd | BinaryOperator::LogicalOr), left, right } => {
                // The value that decides the operator alone (false for &&, true for ||).
                let decisive = op == BinaryOperator::LogicalOr;
                match (self.eval(left, k), self.eval(right, k)) {
                    (Some(a), _) | (_, Some(a)) if a == decisive => Some(decisive),
                    (Some(a), Some(_)) => Some(a),
                    _ => None,
                }
            }
            _ => None,
        }
    }

    /// The local variable a pointer expression points into, if any.
    fn local_root(&self, mut e: Handle<Expression>) -> Option<Handle<LocalVariable>> {
        loop {
            match self.exprs[e] {
                Expression::LocalVariable(v) => return Some(v),
                Expression::Access { base, .. } | Expression::AccessIndex { base, .. } => e = base,
                _ => return None,
            }
        }
    }

    /// Forgets every local that `block` may write (stores, and pointers passed to calls).
    fn forget_written(&self, block: &Block, k: &mut Known) {
        walk(block, &mut |s| match s {
            Statement::Store { pointer, .. } => {
                if let Some(v) = self.local_root(*pointer) {
                    k.vars.remove(&v);
                }
            }
            Statement::Call { arguments, .. } => {
                for a in arguments {
                    if let Some(v) = self.local_root(*a) {
                        k.vars.remove(&v);
                    }
                }
            }
            _ => {}
        });
    }

    /// The pruned `block`, and whether it always leaves the enclosing construct (ends in a
    /// return, break, continue or kill), so that what follows it is dead.
    fn block(&mut self, block: Block, k: &mut Known) -> (Block, bool) {
        let mut out = Block::with_capacity(block.len());
        for (stmt, span) in block.span_into_iter() {
            match stmt {
                Statement::Emit(ref range) => {
                    for h in range.clone() {
                        if let Expression::Load { pointer } = self.exprs[h] {
                            if let Expression::LocalVariable(v) = self.exprs[pointer] {
                                if let Some(&b) = k.vars.get(&v) {
                                    k.loads.insert(h, b);
                                }
                            }
                        }
                    }
                    out.push(stmt, span);
                }
                Statement::Store { pointer, value } => {
                    if let Some(v) = self.local_root(pointer) {
                        match (self.exprs[pointer] == Expression::LocalVariable(v), self.eval(value, k)) {
                            (true, Some(b)) => k.vars.insert(v, b),
                            _ => k.vars.remove(&v),
                        };
                    }
                    out.push(stmt, span);
                }
                Statement::If { condition, accept, reject } => match self.eval(condition, k) {
                    Some(b) => {
                        self.folded += 1;
                        let (taken, exits) = self.block(if b { accept } else { reject }, k);
                        out.extend_block(taken);
                        if exits {
                            return (out, true);
                        }
                    }
                    None => {
                        let mut ka = k.clone();
                        let (accept, ea) = self.block(accept, &mut ka);
                        let mut kr = k.clone();
                        let (reject, er) = self.block(reject, &mut kr);
                        // After the `if`: a local keeps a value both branches leave it with.
                        k.vars = ka.vars.into_iter().filter(|(v, b)| kr.vars.get(v) == Some(b)).collect();
                        out.push(Statement::If { condition, accept, reject }, span);
                        if ea && er {
                            return (out, true);
                        }
                    }
                },
                Statement::Block(b) => {
                    let (b, exits) = self.block(b, k);
                    out.push(Statement::Block(b), span);
                    if exits {
                        return (out, true);
                    }
                }
                Statement::Loop { body, continuing, break_if } => {
                    // The body runs again after its own writes: nothing it writes is known in it.
                    self.forget_written(&body, k);
                    self.forget_written(&continuing, k);
                    let mut kl = k.clone();
                    let (body, _) = self.block(body, &mut kl);
                    let (continuing, _) = self.block(continuing, &mut kl);
                    out.push(Statement::Loop { body, continuing, break_if }, span);
                }
                Statement::Switch { selector, mut cases } => {
                    for c in &cases {
                        self.forget_written(&c.body, k);
                    }
                    for c in &mut cases {
                        let body = std::mem::take(&mut c.body);
                        c.body = self.block(body, &mut k.clone()).0;
                    }
                    out.push(Statement::Switch { selector, cases }, span);
                }
                Statement::Call { ref arguments, .. } => {
                    for &a in arguments {
                        if let Some(v) = self.local_root(a) {
                            k.vars.remove(&v);
                        }
                    }
                    out.push(stmt, span);
                }
                Statement::Return { .. } | Statement::Break | Statement::Continue | Statement::Kill => {
                    out.push(stmt, span);
                    return (out, true);
                }
                other => out.push(other, span),
            }
        }
        (out, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = r#"
override ON: bool = true;
override OFF_BY_DEFAULT: bool = false;
@group(0) @binding(0) var<storage, read_write> out: array<u32>;
fn heavy(x: u32) -> u32 { return x * 3u + 1u; }
fn light(x: u32) -> u32 { return x + 1u; }
fn pick(x: u32) -> u32 {
    if ON && x > 2u {
        return heavy(x);
    }
    let plain = !ON || x == 0u;
    if plain { return light(x); }
    if OFF_BY_DEFAULT { return heavy(x + 7u); }
    return x;
}
@compute @workgroup_size(1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    out[gid.x] = pick(out[gid.x]);
}
"#;

    fn module() -> Module {
        naga::front::wgsl::parse_str(SRC).unwrap()
    }

    fn calls_of(m: &Module, name: &str) -> usize {
        let target = m.functions.iter().find(|(_, f)| f.name.as_deref() == Some(name)).unwrap().0;
        let mut calls = Vec::new();
        m.functions.iter().map(|(_, f)| &f.body).chain(m.entry_points.iter().map(|e| &e.function.body)).for_each(|b| callees(b, &mut calls));
        calls.iter().filter(|&&f| f == target).count()
    }

    fn validate(m: &Module) {
        naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all()).validate(m).expect("the pruned module validates");
    }

    #[test]
    fn off_removes_the_guarded_calls() {
        let full = module();
        assert_eq!(calls_of(&full, "heavy"), 2);
        let p = prune(&full, &[("ON", 0.0)]);
        validate(&p.module);
        // The if setting `ON && x > 2`'s temporary, the if reading it, the if setting
        // `!ON || x == 0`'s, `if plain` (taken: it returns, so `if OFF_BY_DEFAULT` is dead).
        assert_eq!(p.folded, 4);
        assert_eq!(calls_of(&p.module, "heavy"), 0, "both heavy() calls sit behind a false ON or OFF_BY_DEFAULT");
        // `plain` is true without ON: light() returns, and what follows is dead.
        assert_eq!(calls_of(&p.module, "light"), 1);
    }

    #[test]
    fn override_workgroup_sizes_take_the_pipeline_values() {
        let src = "override WG_X: u32 = 8u;\noverride WG_Y: u32 = 4u;\n@group(0) @binding(0) var<storage, read_write> out: array<u32>;\n\
                   @compute @workgroup_size(WG_X, WG_Y, 1)\nfn main(@builtin(global_invocation_id) gid: vec3<u32>) { out[gid.x] = 1u; }\n";
        let m = naga::front::wgsl::parse_str(src).unwrap();
        assert!(m.entry_points[0].workgroup_size_overrides.is_some());
        let p = prune(&m, &[("WG_X", 16.0)]);
        validate(&p.module);
        let ep = &p.module.entry_points[0];
        assert_eq!(ep.workgroup_size, [16, 4, 1], "WG_X from the constants, WG_Y its default");
        assert!(ep.workgroup_size_overrides.is_none());
    }

    #[test]
    fn on_keeps_what_runtime_values_decide() {
        let p = prune(&module(), &[("ON", 1.0)]);
        validate(&p.module);
        // `ON && x > 2` stays a runtime condition: heavy() is kept once (OFF_BY_DEFAULT's is cut).
        assert_eq!(calls_of(&p.module, "heavy"), 1);
        assert_eq!(calls_of(&p.module, "light"), 1);
        let p = prune(&module(), &[("ON", 1.0), ("OFF_BY_DEFAULT", 1.0)]);
        assert_eq!(calls_of(&p.module, "heavy"), 2);
        // The ifs setting the two temporaries and `if OFF_BY_DEFAULT` (taken: it returns, so the
        // last `return x` is dead); the ifs reading the temporaries depend on x.
        assert_eq!(p.folded, 3);
    }
}
