//! Matrix-valued dynamics functions (`regressor_into`, `base_regressor_into`) store each
//! non-zero entry into the caller's matrix right after the last statement it reads, and write
//! nothing for the structurally zero entries.
//!
//! Built as one array expression at the end, every temporary an entry reads stays live until
//! the return, and a function of a few hundred temporaries spends most of its instructions
//! spilling and reloading them (SSE2 has 16 registers). A store right after the entry's last
//! operand ends those live ranges where they would end anyway. (Emitting the statements on
//! demand, entry by entry in column or row order, measured no better under callgrind: LLVM
//! reschedules the straight-line code itself.) Not storing the zeros saves a fill of the whole
//! matrix: a `memset` of a few KB, or one store per zero entry (about 6 % of the classic PSM's
//! regressor), paid on every call.

use std::collections::{BTreeSet, HashMap};

use proc_macro2::{Ident, Literal, Span, TokenStream, TokenTree};
use quote::quote;

/// The statements of a lowered body, one per top-level `;`.
fn split(stmts: TokenStream) -> Vec<TokenStream> {
    let mut out = Vec::new();
    let mut cur = TokenStream::new();
    for tt in stmts {
        let end = matches!(&tt, TokenTree::Punct(p) if p.as_char() == ';');
        cur.extend([tt]);
        if end {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn idents(ts: TokenStream, out: &mut BTreeSet<String>) {
    for tt in ts {
        match tt {
            TokenTree::Ident(i) => {
                out.insert(i.to_string());
            }
            TokenTree::Group(g) => idents(g.stream(), out),
            _ => {}
        }
    }
}

/// The names a `let` statement binds: the identifier after `let`, or those of its tuple or
/// array pattern (`lower` writes no other patterns).
fn bound(stmt: &TokenStream) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    let mut it = stmt.clone().into_iter();
    if !matches!(it.next(), Some(TokenTree::Ident(i)) if i == "let") {
        return names;
    }
    match it.next() {
        Some(TokenTree::Ident(i)) => {
            names.insert(i.to_string());
        }
        Some(TokenTree::Group(g)) => idents(g.stream(), &mut names),
        _ => {}
    }
    names
}

/// The body of `fn(.., y: &mut [[T; _]; _])` whose entries at `positions` (row, column) are
/// `outputs`: `stmts` with each entry's store right after the last statement it reads.
pub fn store_into(
    stmts: TokenStream,
    outputs: Vec<TokenStream>,
    positions: &[(usize, usize)],
) -> TokenStream {
    let stmts = split(stmts);
    let mut last: HashMap<String, usize> = HashMap::new();
    for (k, s) in stmts.iter().enumerate() {
        for name in bound(s) {
            last.insert(name, k);
        }
    }
    // after[0]: the entries that read inputs only; after[k + 1]: those whose last operand
    // statement k binds.
    let mut after: Vec<TokenStream> = vec![TokenStream::new(); stmts.len() + 1];
    let y = Ident::new("y", Span::call_site());
    for (e, &(i, j)) in outputs.into_iter().zip(positions) {
        let mut used = BTreeSet::new();
        idents(e.clone(), &mut used);
        let at = used
            .iter()
            .filter_map(|u| last.get(u))
            .max()
            .map_or(0, |k| k + 1);
        let (i, j) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
        after[at].extend(quote!(#y[#i][#j] = #e;));
    }
    let mut body = TokenStream::new();
    let mut after = after.into_iter();
    body.extend(after.next());
    for (s, a) in stmts.into_iter().zip(after) {
        body.extend(s);
        body.extend(a);
    }
    body
}
