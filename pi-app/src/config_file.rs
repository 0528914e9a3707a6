//! `--config FILE`: a TOML file whose keys mirror the command's flags
//! (`min-area = 50`, `laser-pin = 17`, `blobs = true`; `_` may stand for
//! `-`, and keys may sit in tables such as `[gpio]`). Flags on the command
//! line win over the file. An unknown key is an error naming it.
//!
//! The file is turned into flags and parsed by the same `clap` definition,
//! so a value from the file is checked exactly like the same flag.

use anyhow::{anyhow, bail, Context, Result};
use std::ffi::OsString;
use std::path::PathBuf;

/// Where each flag taken from the file came from, for error messages.
#[derive(Debug, Default, Clone)]
pub struct FromFile {
    pub file: Option<PathBuf>,
    pub keys: Vec<String>,
}

impl FromFile {
    /// Adds "(from key K in FILE)" to a message that mentions `--K`.
    pub fn explain(&self, msg: &str) -> String {
        let Some(file) = &self.file else {
            return msg.to_string();
        };
        for k in &self.keys {
            let flag = format!("--{k}");
            let mentioned = msg.match_indices(&flag).any(|(i, _)| {
                !msg[i + flag.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '-')
            });
            if mentioned {
                return format!("{msg} (key `{k}` in {})", file.display());
            }
        }
        msg.to_string()
    }
}

fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, String, toml::Value)>) {
    for (k, v) in t {
        let shown = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(&shown, inner, out),
            _ => out.push((shown, k.replace('_', "-"), v.clone())),
        }
    }
}

/// Merges the `--config` file (if any) of the sub-command in `args` into
/// `args`: each key not given as a flag becomes `--key=value` right after
/// the sub-command name.
pub fn merge(cmd: &clap::Command, args: Vec<OsString>) -> Result<(Vec<OsString>, FromFile)> {
    let strs: Vec<String> = args
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let Some(sub_at) = strs
        .iter()
        .skip(1)
        .position(|a| !a.starts_with('-'))
        .map(|i| i + 1)
    else {
        return Ok((args, FromFile::default()));
    };
    let Some(sub) = cmd.find_subcommand(&strs[sub_at]) else {
        return Ok((args, FromFile::default()));
    };
    let rest = &strs[sub_at + 1..];
    let mut file = None;
    for (i, a) in rest.iter().enumerate() {
        if a == "--" {
            break;
        }
        if a == "--config" {
            file = Some(
                rest.get(i + 1)
                    .cloned()
                    .ok_or_else(|| anyhow!("--config: needs a FILE"))?,
            );
        } else if let Some(v) = a.strip_prefix("--config=") {
            file = Some(v.to_string());
        }
    }
    let Some(file) = file else {
        return Ok((args, FromFile::default()));
    };
    let path = PathBuf::from(&file);
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("--config {file}: cannot read"))?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| anyhow!("--config {file}: {e}"))?;
    let mut entries = Vec::new();
    flatten("", &table, &mut entries);
    let known: Vec<&clap::Arg> = sub
        .get_arguments()
        .filter(|a| a.get_long().is_some_and(|l| l != "config" && l != "help"))
        .collect();
    let given = |long: &str| {
        rest.iter()
            .take_while(|a| *a != "--")
            .any(|a| a == &format!("--{long}") || a.starts_with(&format!("--{long}=")))
    };
    let mut extra: Vec<OsString> = Vec::new();
    let mut from = FromFile {
        file: Some(path.clone()),
        keys: Vec::new(),
    };
    for (shown, key, value) in entries {
        let Some(arg) = known.iter().find(|a| a.get_long() == Some(key.as_str())) else {
            let mut names: Vec<&str> = known.iter().filter_map(|a| a.get_long()).collect();
            names.sort_unstable();
            bail!(
                "--config {file}: unknown key `{shown}` for `{}`; known keys: {}",
                sub.get_name(),
                names.join(", ")
            );
        };
        if given(&key) {
            continue;
        }
        let takes_value = arg.get_action().takes_values();
        match (&value, takes_value) {
            (toml::Value::Boolean(b), false) => {
                if *b {
                    extra.push(format!("--{key}").into());
                }
            }
            (toml::Value::Boolean(_), true) => {
                bail!("--config {file}: key `{shown}` needs a value, not true/false")
            }
            (_, false) => {
                bail!("--config {file}: key `{shown}` is a switch: write `{key} = true` or `false`")
            }
            (toml::Value::String(s), true) => extra.push(format!("--{key}={s}").into()),
            (toml::Value::Integer(n), true) => extra.push(format!("--{key}={n}").into()),
            (toml::Value::Float(x), true) => extra.push(format!("--{key}={x}").into()),
            (_, true) => bail!("--config {file}: key `{shown}`: expected a string or a number"),
        }
        from.keys.push(key);
    }
    let mut out: Vec<OsString> = args[..=sub_at].to_vec();
    out.extend(extra);
    out.extend(args[sub_at + 1..].iter().cloned());
    Ok((out, from))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Arg, ArgAction, Command};

    fn cmd() -> Command {
        Command::new("laserline").subcommand(
            Command::new("run")
                .arg(Arg::new("min-area").long("min-area"))
                .arg(Arg::new("laser-pin").long("laser-pin"))
                .arg(Arg::new("blobs").long("blobs").action(ArgAction::SetTrue))
                .arg(Arg::new("config").long("config")),
        )
    }

    /// Writes `text` to `name` in `dir`, which the test holds so that it
    /// is removed when the test ends.
    fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    fn args(v: &[&str]) -> Vec<OsString> {
        v.iter().map(OsString::from).collect()
    }

    #[test]
    fn keys_become_flags_and_flags_win() {
        let dir = tempfile::tempdir().unwrap();
        let p = write(
            &dir,
            "a.toml",
            "min_area = 50\nblobs = true\n[gpio]\nlaser-pin = 17\n",
        );
        let ps = p.to_str().unwrap();
        let (out, from) = merge(
            &cmd(),
            args(&["laserline", "run", "--config", ps, "--min-area", "9"]),
        )
        .unwrap();
        let s: Vec<String> = out
            .iter()
            .map(|a| a.to_string_lossy().into_owned())
            .collect();
        assert!(s.contains(&"--blobs".to_string()));
        assert!(s.contains(&"--laser-pin=17".to_string()));
        assert!(!s.iter().any(|a| a == "--min-area=50"), "{s:?}");
        let m = cmd().try_get_matches_from(&out).unwrap();
        let r = m.subcommand_matches("run").unwrap();
        assert_eq!(r.get_one::<String>("min-area").unwrap(), "9");
        assert_eq!(
            from.keys,
            vec!["blobs".to_string(), "laser-pin".to_string()]
        );
        assert!(from.explain("--laser-pin 40: bad").contains("`laser-pin`"));
        assert_eq!(from.explain("--laser-pinx"), "--laser-pinx");
    }

    #[test]
    fn unknown_keys_and_bad_types_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = write(&dir, "b.toml", "[gpio]\nlazer-pin = 17\n");
        let e = merge(
            &cmd(),
            args(&["laserline", "run", "--config", p.to_str().unwrap()]),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("unknown key `gpio.lazer-pin`"),
            "{e}"
        );
        let p = write(&dir, "c.toml", "blobs = 3\n");
        let e = merge(
            &cmd(),
            args(&["laserline", "run", &format!("--config={}", p.display())]),
        )
        .unwrap_err();
        assert!(e.to_string().contains("`blobs` is a switch"), "{e}");
        let p = write(&dir, "d.toml", "min-area = [1]\n");
        assert!(merge(
            &cmd(),
            args(&["laserline", "run", "--config", p.to_str().unwrap()])
        )
        .is_err());
        let p = write(&dir, "e.toml", "min-area = \n");
        let e = merge(
            &cmd(),
            args(&["laserline", "run", "--config", p.to_str().unwrap()]),
        )
        .unwrap_err();
        assert!(e.to_string().contains("e.toml"), "{e}");
        let e = merge(
            &cmd(),
            args(&["laserline", "run", "--config", "/nonexistent.toml"]),
        )
        .unwrap_err();
        assert!(e.to_string().contains("/nonexistent.toml"), "{e}");
    }
}
