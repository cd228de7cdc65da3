//! docs/cli.md's reference part, generated from clap's definitions, so
//! that the manual cannot disagree with `--help`.

/// docs/cli.md's reference part, generated from the definitions in cli/mod.rs
/// (tests/docs.rs checks the committed page against it), so that the manual
/// cannot disagree with `--help`: per command its description, usage, and a
/// table of every flag with its default, values and help.
pub fn manual_markdown() -> String {
    use clap::CommandFactory;
    use std::fmt::Write as _;
    let cell = |s: &str| s.trim().replace('|', "\\|").replace("\n\n", " ").replace('\n', " ");
    let mut cli = super::Cli::command();
    cli.build();
    let mut s = String::new();
    let _ = writeln!(s, "## `vplab`\n");
    let _ = writeln!(s, "{}\n", cli.get_about().map(|a| a.to_string()).unwrap_or_default());
    let _ = writeln!(s, "| command | what it does |\n|---|---|");
    for sub in cli.get_subcommands().filter(|c| c.get_name() != "help") {
        let about = sub.get_about().map(|a| a.to_string()).unwrap_or_default();
        let _ = writeln!(s, "| [`vplab {0}`](#vplab-{0}) | {1} |", sub.get_name(), cell(&about));
    }
    let _ = writeln!(s);
    let names: Vec<String> = cli.get_subcommands().map(|c| c.get_name().to_string()).filter(|n| n != "help").collect();
    for name in names {
        let sub = cli.find_subcommand_mut(&name).expect("listed above");
        let usage = sub.render_usage().to_string();
        let about = sub.get_long_about().or(sub.get_about()).map(|a| a.to_string()).unwrap_or_default();
        let _ = writeln!(s, "## `vplab {name}`\n");
        let _ = writeln!(s, "{}\n", about.trim());
        let _ = writeln!(s, "```text\n{}\n```\n", usage.trim().trim_start_matches("Usage: "));
        let _ = writeln!(s, "| flag | default | meaning |\n|---|---|---|");
        for arg in sub.get_arguments().filter(|a| !a.is_hide_set()) {
            let id = arg.get_id().as_str();
            if id == "help" || id == "version" {
                continue;
            }
            let value = arg.get_value_names().map(|v| v.iter().map(|n| format!("<{n}>")).collect::<Vec<_>>().join(" "));
            let takes_value = arg.get_num_args().is_some_and(|n| n.takes_values());
            let flag = match (arg.get_long(), arg.get_short()) {
                (Some(long), _) if takes_value => format!("`--{long} {}`", value.unwrap_or_else(|| "<VALUE>".into())),
                (Some(long), _) => format!("`--{long}`"),
                (None, Some(short)) => format!("`-{short}`"),
                (None, None) => format!("`{}`", value.unwrap_or_else(|| format!("<{}>", id.to_uppercase()))),
            };
            let defaults: Vec<String> = arg.get_default_values().iter().map(|v| v.to_string_lossy().into_owned()).collect();
            let default = if !takes_value && arg.get_long().is_some() {
                "off".to_string()
            } else if defaults.is_empty() {
                "–".to_string()
            } else {
                format!("`{}`", defaults.join(","))
            };
            let help = arg.get_long_help().or(arg.get_help()).map(|h| h.to_string()).unwrap_or_default();
            let values: Vec<String> = arg
                .get_possible_values()
                .iter()
                .filter(|v| !v.is_hide_set())
                .map(|v| match v.get_help() {
                    Some(h) => format!("`{}`: {}", v.get_name(), h),
                    None => format!("`{}`", v.get_name()),
                })
                .collect();
            // clap's long help lists the values again: keep one list.
            let help = help.split("\n\nPossible values:").next().unwrap_or_default().to_string();
            let mut meaning = cell(&help);
            if !meaning.is_empty() && !meaning.ends_with(['.', ')', ':']) {
                meaning.push('.');
            }
            if !values.is_empty() {
                meaning = format!("{meaning} Values: {}.", cell(&values.join("; ")));
            }
            let _ = writeln!(s, "| {flag} | {default} | {} |", meaning.trim());
        }
        let _ = writeln!(s);
    }
    s.trim_end().to_string()
}
