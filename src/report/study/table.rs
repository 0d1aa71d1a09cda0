//! A table of text cells, rendered as Markdown, HTML and LaTeX (booktabs), and the number
//! format the report's tables use.

use std::fmt::Write as _;

/// Headers and rows; the first `left` columns are text (left-aligned), the rest numbers.
#[derive(Debug, Clone)]
pub struct Table {
    pub headers: Vec<String>,
    pub rows: Vec<Vec<String>>,
    pub left: usize,
}

/// `x` with `sig` significant digits (`-` when absent); exponent notation outside
/// `[1e-3, 1e6)`.
pub fn num(x: Option<f64>, sig: usize) -> String {
    let Some(x) = x.filter(|x| x.is_finite()) else { return "-".into() };
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{:.*e}", sig.saturating_sub(1), x);
    }
    let decimals = (sig as i32 - 1 - mag).max(0) as usize;
    format!("{x:.decimals$}")
}

/// [`num`] of a number without trailing zeros (`250`, `0.05`, `1.5e-7`): at most `sig`
/// significant digits.
pub fn trimmed(x: f64, sig: usize) -> String {
    let s = num(Some(x), sig);
    let trim = |m: &str| if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.').to_owned() } else { m.to_owned() };
    match s.split_once('e') {
        Some((mantissa, exp)) => format!("{}e{exp}", trim(mantissa)),
        None => trim(&s),
    }
}

fn md_escape(s: &str) -> String {
    s.replace('|', "\\|")
}

/// HTML text with `&`, `<`, `>` and `"` escaped.
pub fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// LaTeX text with its special characters escaped.
pub fn tex_escape(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '\\' => o.push_str("\\textbackslash{}"),
            '_' | '%' | '&' | '#' | '$' | '{' | '}' => {
                o.push('\\');
                o.push(c);
            }
            '~' => o.push_str("\\textasciitilde{}"),
            '^' => o.push_str("\\textasciicircum{}"),
            c => o.push(c),
        }
    }
    o
}

impl Table {
    /// GitHub-flavoured Markdown.
    pub fn markdown(&self) -> String {
        let mut o = format!("| {} |\n|", self.headers.iter().map(|h| md_escape(h)).collect::<Vec<_>>().join(" | "));
        for i in 0..self.headers.len() {
            o.push_str(if i < self.left { "---|" } else { "---:|" });
        }
        o.push('\n');
        for r in &self.rows {
            let _ = writeln!(o, "| {} |", r.iter().map(|c| md_escape(c)).collect::<Vec<_>>().join(" | "));
        }
        o
    }

    /// An HTML `<table>`.
    pub fn html(&self) -> String {
        let mut o = String::from("<table>\n<thead><tr>");
        for h in &self.headers {
            let _ = write!(o, "<th>{}</th>", html_escape(h));
        }
        o.push_str("</tr></thead>\n<tbody>\n");
        for r in &self.rows {
            o.push_str("<tr>");
            for (i, c) in r.iter().enumerate() {
                let class = if i < self.left { "" } else { " class=\"n\"" };
                let _ = write!(o, "<td{class}>{}</td>", html_escape(c));
            }
            o.push_str("</tr>\n");
        }
        o.push_str("</tbody>\n</table>\n");
        o
    }

    /// A LaTeX `tabular` with booktabs rules (`\usepackage{booktabs}`).
    pub fn latex(&self, caption: &str) -> String {
        let spec: String = (0..self.headers.len()).map(|i| if i < self.left { 'l' } else { 'r' }).collect();
        let mut o = String::from("% Needs \\usepackage{booktabs}. Written by coload report.\n\\begin{table}\n\\centering\n\\scriptsize\n");
        let _ = writeln!(o, "\\caption{{{}}}", tex_escape(caption));
        let _ = writeln!(o, "\\begin{{tabular}}{{{spec}}}\n\\toprule");
        let _ = writeln!(o, "{} \\\\\n\\midrule", self.headers.iter().map(|h| tex_escape(h)).collect::<Vec<_>>().join(" & "));
        for r in &self.rows {
            let _ = writeln!(o, "{} \\\\", r.iter().map(|c| tex_escape(c)).collect::<Vec<_>>().join(" & "));
        }
        o.push_str("\\bottomrule\n\\end{tabular}\n\\end{table}\n");
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_their_significant_digits() {
        assert_eq!(num(Some(278.29304), 5), "278.29");
        assert_eq!(num(Some(0.0123456), 3), "0.0123");
        assert_eq!(num(Some(1.5e-6), 3), "1.50e-6");
        assert_eq!(num(Some(-2.0), 3), "-2.00");
        assert_eq!(num(None, 3), "-");
        assert_eq!(num(Some(f64::NAN), 3), "-");
    }

    #[test]
    fn latex_escapes_and_uses_booktabs() {
        let t = Table { headers: vec!["point".into(), "cost %".into()], rows: vec![vec!["dual_cap-a1".into(), "+1.0".into()]], left: 1 };
        let tex = t.latex("Paired");
        assert!(tex.contains("\\toprule") && tex.contains("\\midrule") && tex.contains("\\bottomrule"));
        assert!(tex.contains("point & cost \\% \\\\") && tex.contains("dual\\_cap-a1 & +1.0 \\\\"), "{tex}");
        assert!(t.markdown().contains("|---|---:|"));
    }
}
