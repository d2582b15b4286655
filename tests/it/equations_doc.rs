//! The `gaitlab equations` formats (src/equations_doc.rs): LaTeX math to Unicode, and the
//! document's blocks to a LaTeX fragment and to plain text. Expected strings written by hand
//! from the LaTeX and Unicode conventions.

use gaitlab::equations_doc::{math_text, to_latex, to_text};

#[test]
fn math_becomes_unicode() {
    assert_eq!(math_text("\\theta_{1}"), "θ₁");
    assert_eq!(math_text("\\dot{\\theta}_{1}^{2}"), "θ̇₁²");
    assert_eq!(
        math_text("m_{2} \\left(L - a_{2}\\right)^{2}"),
        "m₂ (L - a₂)²"
    );
    assert_eq!(
        math_text("-\\cos\\left(\\theta_{1} + \\theta_{2}\\right)"),
        "-cos(θ₁ + θ₂)"
    );
    assert_eq!(
        math_text("\\frac{M}{\\left(1 + \\beta\\right)}"),
        "M/((1 + β))"
    );
    assert_eq!(math_text("\\frac{1}{2} m"), "½ m");
    assert_eq!(math_text("\\tfrac12 \\dot q^T M"), "½ q̇ᵀ M");
    assert_eq!(math_text("\\sqrt{k}"), "√k");
    assert_eq!(math_text("m_{H}"), "m_H");
    assert_eq!(
        math_text("c_{1-2} \\quad\\text{where } c_{1-2} = x"),
        "c₁₋₂ where c₁₋₂ = x"
    );
}

#[test]
fn blocks_convert() {
    let md = "# T — x\n\n| a | b |\n|---|---|\n| `L` | 1 |\n\n- **hip** (mass $m_{H}$): \n  $$X = x$$\n\n$$M_{x,x} = m$$\n";
    let tex = to_latex(md);
    assert!(tex.contains("\\section*{T — x}"), "{tex}");
    assert!(tex.contains("\\texttt{L} & 1 \\\\"), "{tex}");
    assert!(
        tex.contains("\\item \\textbf{hip} (mass $m_{H}$): $X = x$"),
        "{tex}"
    );
    assert!(tex.contains("\\[ M_{x,x} = m \\]"), "{tex}");
    let text = to_text(md);
    assert!(text.starts_with("T — x\n====="), "{text}");
    assert!(text.contains("  • hip (mass m_H): X = x"), "{text}");
    assert!(text.contains("    M_(x,x) = m"), "{text}");
}
