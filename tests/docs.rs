//! The documentation cannot drift from what it documents:
//! - every number the README and docs/ quote from a committed bench carries
//!   `<!--= EXPR -->` after it and is recomputed from the bench's results
//!   file (docs/DIR/results.csv, or results.json for `DIR:$path`);
//! - docs/cli.md's reference part is what clap's definitions generate
//!   (`VPLAB_BLESS_DOCS=1 cargo test --test docs` rewrites it);
//! - docs/timings.md names every key a render writes into timings.json;
//! - every page of docs/ is reachable from the README, and every relative
//!   link points at a file that exists.
//!
//! The syntax of an annotation: EXPR is arithmetic (`+ - * /` between
//! spaces, parentheses, numbers) over terms `DIR:ROW.COLUMN` (the cell of
//! docs/DIR/results.csv whose `id` is ROW) or `DIR:$a.b.c` (a value of
//! docs/DIR/results.json). A page may say `<!-- numbers: DIR -->` once; its
//! terms may then leave out `DIR:`. The number checked is the last one
//! written before the comment on its line, at the precision it is written
//! with (decimals, or a mantissa's decimals for 3.070e-2).
mod common;

use common::csv_fields;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The pages a reader is sent to: the README, ARCHITECTURE.md and every
/// page of docs/ (the committed bench reports are generated: not checked
/// here, their numbers come from the same run as their results).
fn pages(root: &Path) -> Vec<PathBuf> {
    let mut v = vec![root.join("README.md"), root.join("ARCHITECTURE.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/ exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    v.extend(docs);
    v
}

// ---------------------------------------------------------------- numbers

/// The results files of the committed benches, read once each.
struct Sources {
    root: PathBuf,
    csv: HashMap<String, HashMap<String, HashMap<String, String>>>,
    json: HashMap<String, serde_json::Value>,
}

impl Sources {
    fn new(root: &Path) -> Sources {
        Sources { root: root.to_path_buf(), csv: HashMap::new(), json: HashMap::new() }
    }

    fn cell(&mut self, dir: &str, row: &str, column: &str) -> Result<f64, String> {
        if !self.csv.contains_key(dir) {
            let path = self.root.join("docs").join(dir).join("results.csv");
            let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let mut lines = text.lines();
            let header = csv_fields(lines.next().unwrap_or_default());
            let rows = lines
                .map(|l| {
                    let f = csv_fields(l);
                    (f[0].clone(), header.iter().cloned().zip(f).collect::<HashMap<_, _>>())
                })
                .collect();
            self.csv.insert(dir.to_string(), rows);
        }
        let rows = &self.csv[dir];
        let r = rows.get(row).ok_or_else(|| format!("docs/{dir}/results.csv has no row '{row}'"))?;
        let v = r.get(column).ok_or_else(|| format!("docs/{dir}/results.csv has no column '{column}'"))?;
        v.parse::<f64>().map_err(|_| format!("docs/{dir}/results.csv {row}.{column} is '{v}', not a number"))
    }

    fn value(&mut self, dir: &str, path: &str) -> Result<f64, String> {
        if !self.json.contains_key(dir) {
            let file = self.root.join("docs").join(dir).join("results.json");
            let text = std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?;
            let v = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", file.display()))?;
            self.json.insert(dir.to_string(), v);
        }
        let mut v = &self.json[dir];
        for key in path.split('.') {
            v = match key.parse::<usize>() {
                Ok(i) => v.get(i),
                Err(_) => v.get(key),
            }
            .ok_or_else(|| format!("docs/{dir}/results.json has no '{path}'"))?;
        }
        v.as_f64().ok_or_else(|| format!("docs/{dir}/results.json {path} is {v}, not a number"))
    }

    /// A term: `DIR:ROW.COLUMN`, `DIR:$json.path`, or either without `DIR:`
    /// under a page's default.
    fn term(&mut self, term: &str, default: Option<&str>) -> Result<f64, String> {
        let (dir, rest) = match term.split_once(':') {
            Some((d, r)) => (d, r),
            None => (default.ok_or_else(|| format!("'{term}' names no bench and the page declares none"))?, term),
        };
        if let Some(path) = rest.strip_prefix('$') {
            return self.value(dir, path);
        }
        // Row ids hold no dots; columns hold none either.
        let (row, column) = rest.split_once('.').ok_or_else(|| format!("'{term}' is not ROW.COLUMN"))?;
        self.cell(dir, row, column)
    }
}

/// Evaluates EXPR (operators between spaces, parentheses, numbers, terms).
fn evaluate(expr: &str, src: &mut Sources, default: Option<&str>) -> Result<f64, String> {
    let spaced = expr.replace('(', " ( ").replace(')', " ) ");
    let tokens: Vec<&str> = spaced.split_whitespace().collect();
    fn sum(t: &[&str], i: &mut usize, src: &mut Sources, d: Option<&str>) -> Result<f64, String> {
        let mut v = product(t, i, src, d)?;
        while *i < t.len() && (t[*i] == "+" || t[*i] == "-") {
            let op = t[*i];
            *i += 1;
            let r = product(t, i, src, d)?;
            v = if op == "+" { v + r } else { v - r };
        }
        Ok(v)
    }
    fn product(t: &[&str], i: &mut usize, src: &mut Sources, d: Option<&str>) -> Result<f64, String> {
        let mut v = atom(t, i, src, d)?;
        while *i < t.len() && (t[*i] == "*" || t[*i] == "/") {
            let op = t[*i];
            *i += 1;
            let r = atom(t, i, src, d)?;
            v = if op == "*" { v * r } else { v / r };
        }
        Ok(v)
    }
    fn atom(t: &[&str], i: &mut usize, src: &mut Sources, d: Option<&str>) -> Result<f64, String> {
        let tok = *t.get(*i).ok_or("the expression ends early")?;
        *i += 1;
        match tok {
            "(" => {
                let v = sum(t, i, src, d)?;
                if t.get(*i) != Some(&")") {
                    return Err("a '(' is not closed".into());
                }
                *i += 1;
                Ok(v)
            }
            "-" => Ok(-atom(t, i, src, d)?),
            _ => match tok.parse::<f64>() {
                Ok(v) => Ok(v),
                Err(_) => src.term(tok, d),
            },
        }
    }
    let mut i = 0;
    let v = sum(&tokens, &mut i, src, default)?;
    if i != tokens.len() {
        return Err(format!("unexpected '{}' in the expression", tokens[i]));
    }
    Ok(v)
}

/// The last number written in `text` (sign, digits with thousands commas,
/// decimals, exponent), and the text after it.
fn last_number(text: &str) -> Option<(String, &str)> {
    let b: Vec<char> = text.chars().collect();
    let mut found = None;
    let mut i = 0;
    while i < b.len() {
        let starts =
            b[i].is_ascii_digit() && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == '.' || b[i - 1] == '_'));
        if !starts {
            i += 1;
            continue;
        }
        let begin =
            if i > 0 && (b[i - 1] == '-' || b[i - 1] == '−') && (i < 2 || !b[i - 2].is_alphanumeric()) { i - 1 } else { i };
        let mut j = i;
        let digits = |j: &mut usize| {
            while *j < b.len() && b[*j].is_ascii_digit() {
                *j += 1;
            }
        };
        digits(&mut j);
        // Thousands groups: ",ddd" not followed by another digit.
        while j + 3 < b.len()
            && b[j] == ','
            && b[j + 1..j + 4].iter().all(|c| c.is_ascii_digit())
            && b.get(j + 4).is_none_or(|c| !c.is_ascii_digit())
        {
            j += 4;
        }
        if j + 1 < b.len() && b[j] == '.' && b[j + 1].is_ascii_digit() {
            j += 1;
            digits(&mut j);
        }
        if j + 1 < b.len() && (b[j] == 'e' || b[j] == 'E') {
            let k = if j + 2 < b.len() && (b[j + 1] == '-' || b[j + 1] == '+') { j + 2 } else { j + 1 };
            if k < b.len() && b[k].is_ascii_digit() {
                j = k;
                digits(&mut j);
            }
        }
        let s: String = b[begin..j].iter().collect::<String>().replace('−', "-");
        found = Some((s, j));
        i = j;
    }
    let (s, end) = found?;
    let byte_end = text.char_indices().nth(end).map_or(text.len(), |(k, _)| k);
    Some((s, &text[byte_end..]))
}

/// `value` written at the precision of `quoted` (its decimals, or its
/// mantissa's).
fn at_precision_of(value: f64, quoted: &str) -> String {
    let plain = quoted.replace(',', "");
    match plain.split_once(['e', 'E']) {
        Some((mantissa, _)) => {
            let d = mantissa.split_once('.').map_or(0, |(_, f)| f.len());
            format!("{value:.d$e}")
        }
        None => {
            let d = plain.split_once('.').map_or(0, |(_, f)| f.len());
            format!("{value:.d$}")
        }
    }
}

/// Every annotated number of `text` against its expression: one message per
/// number that is wrong (or whose expression cannot be evaluated), naming
/// the page, the line and the sentence.
fn check_numbers(page: &str, text: &str, src: &mut Sources) -> (usize, Vec<String>) {
    let default = text.find("<!-- numbers: ").map(|k| {
        let rest = &text[k + "<!-- numbers: ".len()..];
        rest[..rest.find("-->").unwrap_or(rest.len())].trim().to_string()
    });
    let (mut checked, mut wrong) = (0, Vec::new());
    for (n, line) in text.lines().enumerate() {
        let mut from = 0;
        while let Some(k) = line[from..].find("<!--=") {
            let start = from + k;
            let Some(len) = line[start..].find("-->") else {
                wrong.push(format!("{page}:{}: an annotation is not closed on its line", n + 1));
                break;
            };
            let expr = &line[start + 5..start + len];
            from = start + len + 3;
            // The syntax quoted as code (`<!--= EXPR -->`) is not an annotation.
            if line[..start].ends_with('`') {
                continue;
            }
            checked += 1;
            let sentence = line.trim();
            let Some((quoted, gap)) = last_number(&line[..start]) else {
                wrong.push(format!("{page}:{}: no number before '<!--={expr}-->' in: {sentence}", n + 1));
                continue;
            };
            let gap = gap.trim();
            if gap.chars().count() > 12 || gap.contains("-->") {
                wrong.push(format!("{page}:{}: the annotation '{}' is not next to a number in: {sentence}", n + 1, expr.trim()));
                continue;
            }
            match evaluate(expr, src, default.as_deref()) {
                Err(e) => wrong.push(format!("{page}:{}: {e} (in '{}')", n + 1, expr.trim())),
                Ok(v) => {
                    let want = at_precision_of(v, &quoted);
                    if want != quoted.replace(',', "") {
                        wrong.push(format!(
                            "{page}:{}: says {quoted} where the results give {want} ({} = {v}), in: {sentence}",
                            n + 1,
                            expr.trim()
                        ));
                    }
                }
            }
        }
    }
    (checked, wrong)
}

#[test]
fn quoted_numbers_match_the_committed_results() {
    let root = root();
    let mut src = Sources::new(&root);
    let (mut checked, mut wrong) = (0, Vec::new());
    for page in pages(&root) {
        let text = std::fs::read_to_string(&page).unwrap();
        let name = page.strip_prefix(&root).unwrap().display().to_string();
        let (c, w) = check_numbers(&name, &text, &mut src);
        checked += c;
        wrong.extend(w);
    }
    assert!(wrong.is_empty(), "{} of {checked} quoted numbers are wrong:\n{}", wrong.len(), wrong.join("\n"));
    // The README's headline table quotes the benches: at least its figures are checked.
    assert!(checked >= 10, "only {checked} annotated numbers: the README's headline table should carry them");
}

/// The checker itself, on a bench of its own: a quoted number passes, and
/// the same page fails, naming its sentence, once the result is edited.
#[test]
fn an_edited_result_names_the_sentence_it_breaks() {
    let dir = tempfile::tempdir().unwrap();
    let bench = dir.path().join("docs/bench-x");
    std::fs::create_dir_all(&bench).unwrap();
    let csv = |speedup: &str| {
        format!("id,device,thesis_speedup,rmse\nrsm-1024-8x8,\"llvmpipe (LLVM 15, 256 bits)\",{speedup},0.0206331\nrsm-1024-1x1,x,1,0.02155\n")
    };
    std::fs::write(bench.join("results.csv"), csv("14.337627")).unwrap();
    std::fs::write(
        bench.join("results.json"),
        r#"{"groundtruth": {"exhaustive_vs_groundtruth": {"rmse_corrected": 0.030702}}, "rows": [{"x": 2}]}"#,
    )
    .unwrap();
    let page = "<!-- numbers: bench-x -->\n\
        RSM 8x8 is **14.3×**<!--= rsm-1024-8x8.thesis_speedup --> faster, at RMSE 0.0206<!--= bench-x:rsm-1024-8x8.rmse -->.\n\
        Its error grew by 4.4%<!--= 100 * (rsm-1024-1x1.rmse - rsm-1024-8x8.rmse) / rsm-1024-8x8.rmse -->; \
        visibility costs 3.070e-2<!--= $groundtruth.exhaustive_vs_groundtruth.rmse_corrected --> and 1,650<!--= 1650 -->, \
        −2<!--= 0 - $rows.0.x --> (a row of results.json).\n";
    let mut src = Sources::new(dir.path());
    let (checked, wrong) = check_numbers("page.md", page, &mut src);
    assert_eq!(checked, 6);
    assert!(wrong.is_empty(), "{wrong:?}");

    // The result edited: the sentence that quotes it is named.
    std::fs::write(bench.join("results.csv"), csv("13.9")).unwrap();
    let mut src = Sources::new(dir.path());
    let (_, wrong) = check_numbers("page.md", page, &mut src);
    assert_eq!(wrong.len(), 1, "{wrong:?}");
    assert!(wrong[0].starts_with("page.md:2: says 14.3 where the results give 13.9"), "{}", wrong[0]);
    assert!(wrong[0].contains("RSM 8x8 is **14.3×**"), "{}", wrong[0]);

    // Precision is the quoted number's: 0.021 does not stand for 0.0206.
    let (_, wrong) = check_numbers("p.md", "RMSE 0.021<!--= bench-x:rsm-1024-8x8.rmse -->\n", &mut src);
    assert!(wrong.is_empty(), "{wrong:?}");
    let (_, wrong) = check_numbers("p.md", "RMSE 0.0207<!--= bench-x:rsm-1024-8x8.rmse -->\n", &mut src);
    assert_eq!(wrong.len(), 1, "{wrong:?}");
    // A missing row, column or file is an error, not a pass.
    for bad in ["bench-x:rsm-64-8x8.rmse", "bench-x:rsm-1024-8x8.flip", "bench-y:rsm-1024-8x8.rmse", "rsm-1024-8x8.rmse"] {
        let (_, wrong) = check_numbers("p.md", &format!("x 1.0<!--= {bad} -->\n"), &mut src);
        assert_eq!(wrong.len(), 1, "{bad}: {wrong:?}");
    }
    // An annotation far from its number, or with none, is refused.
    let (_, wrong) =
        check_numbers("p.md", "14.3 is what the text says much later<!--= bench-x:rsm-1024-8x8.thesis_speedup -->\n", &mut src);
    assert_eq!(wrong.len(), 1, "{wrong:?}");
}

#[test]
fn numbers_are_read_as_written() {
    assert_eq!(last_number("at 8x8 14.3× "), Some(("14.3".into(), "× ")));
    assert_eq!(last_number("RMSE 3.070e-2 ").map(|x| x.0), Some("3.070e-2".into()));
    assert_eq!(last_number("SSD 235,973").map(|x| x.0), Some("235,973".into()));
    assert_eq!(last_number("a list 1, 2, 3").map(|x| x.0), Some("3".into()));
    assert_eq!(last_number("bias −2.0%").map(|x| x.0), Some("-2.0".into()));
    assert_eq!(last_number("rsm-1024").map(|x| x.0), Some("1024".into()));
    assert_eq!(last_number("no digits"), None);
    assert_eq!(at_precision_of(14.337, "14.3"), "14.3");
    assert_eq!(at_precision_of(0.030702, "3.070e-2"), "3.070e-2");
    assert_eq!(at_precision_of(1650.4, "1,650"), "1650");
}

// ------------------------------------------------------------- cli.md

const BEGIN: &str = "<!-- BEGIN generated from vplab's clap definitions (vplab::cli::manual_markdown): `VPLAB_BLESS_DOCS=1 cargo test --test docs` rewrites it -->";
const END: &str = "<!-- END generated -->";

#[test]
fn the_cli_manual_is_what_clap_generates() {
    let path = root().join("docs/cli.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let generated = vplab::cli::manual_markdown();
    let (Some(b), Some(e)) = (text.find(BEGIN), text.find(END)) else {
        panic!("docs/cli.md lacks the markers of its generated part:\n{BEGIN}\n{END}");
    };
    let current = &text[b + BEGIN.len()..e];
    let want = format!("\n{generated}\n");
    if current != want {
        if std::env::var_os("VPLAB_BLESS_DOCS").is_some() {
            let new = format!("{}{BEGIN}{want}{}", &text[..b], &text[e..]);
            std::fs::write(&path, new).unwrap();
            return;
        }
        let first = current.lines().zip(want.lines()).position(|(a, b)| a != b);
        panic!(
            "docs/cli.md disagrees with vplab's --help (first differing line {:?}); run `VPLAB_BLESS_DOCS=1 cargo test --test docs` and commit it",
            first.map(|i| want.lines().nth(i).unwrap_or_default())
        );
    }
    // Every command and every long flag is in it.
    use clap::CommandFactory;
    for sub in vplab::cli::Cli::command().get_subcommands() {
        assert!(generated.contains(&format!("## `vplab {}`", sub.get_name())), "{}", sub.get_name());
        for arg in sub.get_arguments() {
            if let Some(long) = arg.get_long() {
                assert!(generated.contains(&format!("`--{long}")), "vplab {} --{long}", sub.get_name());
            }
        }
    }
}

// ------------------------------------------------------------- links

/// The relative link targets of a Markdown page (`](target)`), without anchors.
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(k) = rest.find("](") {
        rest = &rest[k + 2..];
        let Some(end) = rest.find(')') else { break };
        let target = rest[..end].split('#').next().unwrap_or_default().trim();
        if !target.is_empty() && !target.contains("://") && !target.starts_with("mailto:") {
            out.push(target.to_string());
        }
    }
    out
}

#[test]
fn every_page_is_reachable_from_the_readme_and_every_link_resolves() {
    let root = root();
    let mut seen = BTreeSet::new();
    let mut todo = vec![root.join("README.md")];
    let mut broken = Vec::new();
    while let Some(page) = todo.pop() {
        let page = page.canonicalize().unwrap();
        if !seen.insert(page.clone()) {
            continue;
        }
        let text = std::fs::read_to_string(&page).unwrap();
        for target in links(&text) {
            let path = page.parent().unwrap().join(&target);
            if !path.exists() {
                broken.push(format!("{}: {target}", page.strip_prefix(root.canonicalize().unwrap()).unwrap().display()));
            } else if path.extension().is_some_and(|e| e == "md")
                && path.canonicalize().unwrap().starts_with(root.canonicalize().unwrap())
            {
                todo.push(path);
            }
        }
    }
    assert!(broken.is_empty(), "links to files that do not exist:\n{}", broken.join("\n"));
    for page in pages(&root) {
        assert!(seen.contains(&page.canonicalize().unwrap()), "{} is not reachable from README.md", page.display());
    }
    // The README is the front door: short, and without the project's history.
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let lines = readme.lines().count();
    assert!(lines <= 160, "README.md has {lines} lines; the manual belongs in docs/");
    assert!(!readme.to_lowercase().contains("issue "), "README.md speaks of issues: history belongs in docs/measurements.md");
}

// ------------------------------------------------------------- timings.json

/// Every key path of a JSON value: object keys joined by '.', array elements
/// as `[]`, a trailing `[]` dropped for arrays of scalars.
fn key_paths(v: &serde_json::Value, prefix: &str, out: &mut BTreeSet<String>) {
    match v {
        serde_json::Value::Object(m) => {
            if m.is_empty() && !prefix.is_empty() {
                out.insert(prefix.to_string());
            }
            for (k, x) in m {
                key_paths(x, &if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, out);
            }
        }
        serde_json::Value::Array(a) => {
            let objects = a.iter().any(|x| x.is_object() || x.is_array());
            if !objects {
                out.insert(prefix.to_string());
            }
            for x in a.iter().filter(|x| x.is_object() || x.is_array()) {
                key_paths(x, &format!("{prefix}[]"), out);
            }
        }
        _ => {
            out.insert(prefix.to_string());
        }
    }
}

#[test]
fn every_timings_json_key_is_documented() {
    let doc = std::fs::read_to_string(root().join("docs/timings.md")).unwrap();
    let small = ["--size", "64x48", "--indirect-size", "32x24", "--rsm-size", "48x48"];
    let timed = ["--frames", "2", "--warmup", "0"];
    let configs: Vec<Vec<&str>> = vec![
        vec!["--technique", "direct"],
        vec!["--technique", "rsm", "--pattern", "2x2", "--split", "direct", "--point", "0.278,0.4,0.279"],
        vec!["--technique", "sii", "--pattern", "4x4", "--reconstruction", "gaussian", "--split", "remap"],
        vec!["--technique", "sii", "--sun", "0.3,-1,-0.4", "--serialize-stages", "--exposure", "1"],
        vec!["--technique", "exhaustive"],
    ];
    let mut paths = BTreeSet::new();
    for c in &configs {
        let run = common::render_checked(&[&small[..], &timed[..], &c[..]].concat());
        key_paths(&run.timings_json(), "", &mut paths);
    }
    let run = common::render_checked(&[&small[..], &["--technique", "groundtruth", "--spp", "8"][..]].concat());
    key_paths(&run.timings_json(), "", &mut paths);
    let missing: Vec<&String> = paths.iter().filter(|p| !doc.contains(&format!("`{p}`"))).collect();
    assert!(missing.is_empty(), "timings.json keys docs/timings.md does not name (in backticks):\n{missing:#?}");
    assert!(paths.len() > 150, "{} keys: the renders should cover every technique", paths.len());
}
