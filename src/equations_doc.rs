//! The equations document (Markdown with LaTeX math, models/NAME.md) in the two other formats
//! of `gaitlab equations`: a LaTeX fragment for a paper (`--latex`) and plain Unicode for a
//! terminal (`--format text`).
//!
//! The document uses a small Markdown subset — `#`–`###` headings, paragraphs, `- ` items,
//! pipe tables, `**bold**`, `` `code` ``, inline `$…$` and display `$$…$$` math — and the
//! LaTeX subset that codegen's `latex` module writes; both converters handle exactly those.

/// The output format of `gaitlab equations`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum DocFormat {
    // (Plain comments, not doc comments: clap would print them as a list of possible values.)
    // The Markdown document with LaTeX math (models/NAME.md).
    Markdown,
    // A LaTeX fragment (sections, tables, `\[ … \]` displays) to `\input` into a paper.
    Latex,
    // Plain Unicode text for a terminal: θ₁, θ̇₁², cos(θ₁ + θ₂), a/b.
    Text,
}

/// The document `md` in `format`.
pub fn convert(md: &str, format: DocFormat) -> String {
    match format {
        DocFormat::Markdown => md.to_string(),
        DocFormat::Latex => to_latex(md),
        DocFormat::Text => to_text(md),
    }
}

/// One block of the document.
enum Block<'a> {
    Heading(usize, &'a str),
    Display(&'a str),
    Item(String),
    Table(Vec<Vec<String>>),
    Paragraph(String),
}

/// Splits the document into blocks (an item's indented continuation lines join the item).
fn blocks(md: &str) -> Vec<Block<'_>> {
    let mut out: Vec<Block> = Vec::new();
    for line in md.lines() {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(h) = heading(t) {
            out.push(h);
        } else if let Some(m) = t.strip_prefix("$$").and_then(|r| r.strip_suffix("$$")) {
            match out.last_mut() {
                Some(Block::Item(s)) if line.starts_with("  ") => {
                    s.push_str(&format!(" $${m}$$"));
                }
                _ => out.push(Block::Display(m)),
            }
        } else if let Some(item) = t.strip_prefix("- ") {
            out.push(Block::Item(item.to_string()));
        } else if t.starts_with('|') {
            let cells: Vec<String> = t
                .trim_matches('|')
                .split(" | ")
                .map(|c| c.trim().replace("\\|", "|"))
                .collect();
            if cells.iter().all(|c| c.chars().all(|ch| ch == '-')) {
                continue;
            }
            match out.last_mut() {
                Some(Block::Table(rows)) => rows.push(cells),
                _ => out.push(Block::Table(vec![cells])),
            }
        } else {
            out.push(Block::Paragraph(t.to_string()));
        }
    }
    out
}

fn heading(t: &str) -> Option<Block<'_>> {
    let level = t.chars().take_while(|&c| c == '#').count();
    if (1..=3).contains(&level) {
        t[level..]
            .strip_prefix(' ')
            .map(|h| Block::Heading(level, h))
    } else {
        None
    }
}

/// Splits Markdown text into (is math, piece) at `$…$` and `$$…$$`.
fn math_pieces(s: &str) -> Vec<(bool, String)> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(i) = rest.find('$') {
        let delim = if rest[i..].starts_with("$$") {
            "$$"
        } else {
            "$"
        };
        let after = &rest[i + delim.len()..];
        let Some(j) = after.find(delim) else { break };
        out.push((false, rest[..i].to_string()));
        out.push((true, after[..j].to_string()));
        rest = &after[j + delim.len()..];
    }
    out.push((false, rest.to_string()));
    out
}

// ---------------------------------------------------------------------------------------------
// LaTeX

/// The document as a LaTeX fragment: `\section*`…, `itemize`, `tabular`, `\[ … \]`.
pub fn to_latex(md: &str) -> String {
    let mut out = String::from("% gaitlab equations document (LaTeX fragment; needs amsmath)\n");
    let mut in_list = false;
    for b in blocks(md) {
        let is_item = matches!(b, Block::Item(_));
        if in_list && !is_item {
            out.push_str("\\end{itemize}\n");
        }
        if is_item && !in_list {
            out.push_str("\\begin{itemize}\n");
        }
        in_list = is_item;
        match b {
            Block::Heading(level, h) => {
                let cmd = ["section", "subsection", "subsubsection"][level - 1];
                out.push_str(&format!("\\{cmd}*{{{}}}\n", latex_text(h)));
            }
            Block::Display(m) => out.push_str(&format!("\\[ {m} \\]\n")),
            Block::Item(s) => out.push_str(&format!("  \\item {}\n", latex_text(&s))),
            Block::Table(rows) => {
                let cols = rows.first().map_or(1, Vec::len);
                out.push_str(&format!("\\begin{{tabular}}{{{}}}\n", "l".repeat(cols)));
                for (k, r) in rows.iter().enumerate() {
                    let cells: Vec<String> = r.iter().map(|c| latex_text(c)).collect();
                    out.push_str(&format!("  {} \\\\\n", cells.join(" & ")));
                    if k == 0 {
                        out.push_str("  \\hline\n");
                    }
                }
                out.push_str("\\end{tabular}\n");
            }
            Block::Paragraph(p) => out.push_str(&format!("{}\n\n", latex_text(&p))),
        }
    }
    if in_list {
        out.push_str("\\end{itemize}\n");
    }
    out
}

/// Markdown text to LaTeX text: math kept (`$$…$$` displayed), `**b**` → `\textbf{b}`,
/// `` `c` `` → `\texttt{c}`, LaTeX's special characters escaped outside math.
fn latex_text(s: &str) -> String {
    let mut out = String::new();
    for (math, piece) in math_pieces(s) {
        if math {
            out.push_str(&format!("${piece}$"));
            continue;
        }
        let mut code = false;
        let mut bold = false;
        let mut chars = piece.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '`' => {
                    out.push_str(if code { "}" } else { "\\texttt{" });
                    code = !code;
                }
                '*' if chars.peek() == Some(&'*') => {
                    chars.next();
                    out.push_str(if bold { "}" } else { "\\textbf{" });
                    bold = !bold;
                }
                '_' | '%' | '&' | '#' | '{' | '}' => {
                    out.push('\\');
                    out.push(c);
                }
                '^' => out.push_str("\\^{}"),
                '~' => out.push_str("\\~{}"),
                '\\' => out.push_str("\\textbackslash{}"),
                c => out.push(c),
            }
        }
        if code || bold {
            out.push('}');
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Plain text

/// The document as plain Unicode text: headings underlined, math converted ([`math_text`]).
pub fn to_text(md: &str) -> String {
    let mut out = String::new();
    for b in blocks(md) {
        match b {
            Block::Heading(level, h) => {
                let h = plain_text(h);
                let rule = ['=', '-', '~'][level - 1];
                let width = h.chars().count();
                out.push_str(&format!("\n{h}\n{}\n\n", rule.to_string().repeat(width)));
            }
            Block::Display(m) => out.push_str(&format!("    {}\n", math_text(m))),
            Block::Item(s) => out.push_str(&format!("  • {}\n", plain_text(&s))),
            Block::Table(rows) => table_text(&mut out, &rows),
            Block::Paragraph(p) => out.push_str(&format!("{}\n\n", plain_text(&p))),
        }
    }
    out.trim_start().to_string()
}

/// A table with aligned columns.
fn table_text(out: &mut String, rows: &[Vec<String>]) {
    let rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| r.iter().map(|c| plain_text(c)).collect())
        .collect();
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let width: Vec<usize> = (0..cols)
        .map(|k| {
            rows.iter()
                .filter_map(|r| r.get(k))
                .map(|c| c.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for r in &rows {
        let cells: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(k, c)| format!("{c:<w$}", w = width[k]))
            .collect();
        out.push_str(&format!("  {}\n", cells.join("  ").trim_end()));
    }
    out.push('\n');
}

/// Markdown text to plain text: math converted, `**` and backticks dropped.
fn plain_text(s: &str) -> String {
    math_pieces(s)
        .into_iter()
        .map(|(math, p)| {
            if math {
                math_text(&p)
            } else {
                p.replace("**", "").replace('`', "")
            }
        })
        .collect()
}

/// LaTeX math to Unicode: `\theta_{1}` → `θ₁`, `\dot{\theta}_{1}^{2}` → `θ̇₁²`,
/// `\sin\left(x\right)` → `sin(x)`, `\frac{a}{b}` → `a/b` (parenthesised when longer than one
/// symbol), `\sqrt{x}` → `√(x)`; an unknown command keeps its name.
pub fn math_text(m: &str) -> String {
    let chars: Vec<char> = m.chars().collect();
    let mut p = MathText { c: &chars, i: 0 };
    let s = p.sequence(None);
    squeeze_spaces(&s)
}

fn squeeze_spaces(s: &str) -> String {
    let mut out = String::new();
    for w in s.split(' ').filter(|w| !w.is_empty()) {
        if !out.is_empty() {
            out.push(' ');
        }
        out.push_str(w);
    }
    out
}

struct MathText<'a> {
    c: &'a [char],
    i: usize,
}

impl MathText<'_> {
    fn peek(&self) -> Option<char> {
        self.c.get(self.i).copied()
    }

    /// Converts until `end` (not consumed past) or the end of the input.
    fn sequence(&mut self, end: Option<char>) -> String {
        let mut out = String::new();
        while let Some(c) = self.peek() {
            if Some(c) == end {
                break;
            }
            self.i += 1;
            match c {
                '\\' => out.push_str(&self.command()),
                '{' => {
                    let inner = self.sequence(Some('}'));
                    self.i += 1;
                    out.push_str(&inner);
                }
                '_' => {
                    let arg = self.argument();
                    out.push_str(&script(&arg, SUB, '_'));
                }
                '^' => {
                    let arg = self.argument();
                    out.push_str(&script(&arg, SUPER, '^'));
                }
                c => out.push(c),
            }
        }
        out
    }

    /// One argument: a braced group or a single character (or command); spaces before it are
    /// skipped, as TeX does after a command name.
    fn argument(&mut self) -> String {
        while self.peek() == Some(' ') {
            self.i += 1;
        }
        match self.peek() {
            Some('{') => {
                self.i += 1;
                let s = self.sequence(Some('}'));
                self.i += 1;
                s
            }
            Some('\\') => {
                self.i += 1;
                self.command()
            }
            Some(c) => {
                self.i += 1;
                c.to_string()
            }
            None => String::new(),
        }
    }

    fn command(&mut self) -> String {
        let start = self.i;
        while self.peek().is_some_and(|c| c.is_ascii_alphabetic()) {
            self.i += 1;
        }
        let name: String = self.c[start..self.i].iter().collect();
        if name.is_empty() {
            // `\,`, `\ `, `\\`, `\{`…: a space or the character itself.
            let c = self.peek().unwrap_or(' ');
            self.i += 1;
            return match c {
                ',' | ' ' | ';' | '!' => " ".into(),
                '\\' => "; ".into(),
                c => c.to_string(),
            };
        }
        match name.as_str() {
            "left" | "right" => {
                let c = self.peek().unwrap_or(' ');
                self.i += 1;
                if c == '.' {
                    String::new()
                } else {
                    c.to_string()
                }
            }
            "frac" | "tfrac" | "dfrac" => {
                let a = self.argument();
                let b = self.argument();
                if a == "1" && b == "2" {
                    return "½".into();
                }
                format!("{}/{}", group(&a), group(&b))
            }
            "sqrt" => format!("√{}", group(&self.argument())),
            "dot" => format!("{}\u{307}", self.argument()),
            "ddot" => format!("{}\u{308}", self.argument()),
            "text" | "mathrm" | "mathbf" | "operatorname" => self.argument(),
            "quad" | "qquad" => "   ".into(),
            _ => symbol_text(&name),
        }
    }
}

/// Parentheses around `s` unless it is one symbol (letters, digits, marks and scripts).
fn group(s: &str) -> String {
    let s = s.trim();
    let simple = s.chars().all(|c| {
        c.is_alphanumeric()
            || ('\u{300}'..='\u{36f}').contains(&c)
            || SUB.iter().chain(SUPER.iter()).any(|(_, u)| *u == c)
    });
    if simple && !s.is_empty() {
        s.to_string()
    } else {
        format!("({s})")
    }
}

const SUB: &[(char, char)] = &[
    ('0', '₀'),
    ('1', '₁'),
    ('2', '₂'),
    ('3', '₃'),
    ('4', '₄'),
    ('5', '₅'),
    ('6', '₆'),
    ('7', '₇'),
    ('8', '₈'),
    ('9', '₉'),
    ('+', '₊'),
    ('-', '₋'),
    ('(', '₍'),
    (')', '₎'),
    ('a', 'ₐ'),
    ('e', 'ₑ'),
    ('h', 'ₕ'),
    ('i', 'ᵢ'),
    ('j', 'ⱼ'),
    ('k', 'ₖ'),
    ('l', 'ₗ'),
    ('m', 'ₘ'),
    ('n', 'ₙ'),
    ('o', 'ₒ'),
    ('p', 'ₚ'),
    ('r', 'ᵣ'),
    ('s', 'ₛ'),
    ('t', 'ₜ'),
    ('x', 'ₓ'),
];

const SUPER: &[(char, char)] = &[
    ('0', '⁰'),
    ('1', '¹'),
    ('2', '²'),
    ('3', '³'),
    ('4', '⁴'),
    ('5', '⁵'),
    ('6', '⁶'),
    ('7', '⁷'),
    ('8', '⁸'),
    ('9', '⁹'),
    ('+', '⁺'),
    ('-', '⁻'),
    ('(', '⁽'),
    (')', '⁾'),
    ('T', 'ᵀ'),
    ('n', 'ⁿ'),
    ('i', 'ⁱ'),
];

/// `s` in sub- or superscript characters where every character has one, else `_(s)` / `^(s)`
/// (`_s` / `^s` for a single character).
fn script(s: &str, table: &[(char, char)], mark: char) -> String {
    let mapped: Option<String> = s
        .chars()
        .filter(|&c| c != ' ')
        .map(|c| table.iter().find(|(a, _)| *a == c).map(|(_, u)| *u))
        .collect();
    match mapped {
        Some(m) if !m.is_empty() => m,
        _ => {
            if s.chars().count() == 1 {
                format!("{mark}{s}")
            } else {
                format!("{mark}({s})")
            }
        }
    }
}

/// The Unicode of a LaTeX symbol command (`theta` → `θ`, `sin` → `sin`).
fn symbol_text(name: &str) -> String {
    const GREEK: &[(&str, &str)] = &[
        ("alpha", "α"),
        ("beta", "β"),
        ("gamma", "γ"),
        ("delta", "δ"),
        ("epsilon", "ε"),
        ("zeta", "ζ"),
        ("eta", "η"),
        ("theta", "θ"),
        ("iota", "ι"),
        ("kappa", "κ"),
        ("lambda", "λ"),
        ("mu", "μ"),
        ("nu", "ν"),
        ("xi", "ξ"),
        ("pi", "π"),
        ("rho", "ρ"),
        ("sigma", "σ"),
        ("tau", "τ"),
        ("upsilon", "υ"),
        ("phi", "φ"),
        ("varphi", "φ"),
        ("chi", "χ"),
        ("psi", "ψ"),
        ("omega", "ω"),
        ("Gamma", "Γ"),
        ("Delta", "Δ"),
        ("Theta", "Θ"),
        ("Lambda", "Λ"),
        ("Xi", "Ξ"),
        ("Pi", "Π"),
        ("Sigma", "Σ"),
        ("Phi", "Φ"),
        ("Psi", "Ψ"),
        ("Omega", "Ω"),
        ("partial", "∂"),
        ("sum", "Σ"),
        ("cdot", "·"),
        ("times", "×"),
        ("le", "≤"),
        ("ge", "≥"),
        ("ln", "ln"),
        ("to", "→"),
    ];
    GREEK
        .iter()
        .find(|(n, _)| *n == name)
        .map_or_else(|| name.to_string(), |(_, u)| (*u).to_string())
}
