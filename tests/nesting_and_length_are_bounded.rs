//! Class 1, unbounded recursion: no stack expression, however long its chains of weights, `+`,
//! `/` and `<<`, or however deep its brackets, overflows the stack. The parser works in a loop;
//! an expression is at most 4096 bytes and 64 brackets deep, and an error shows at most a
//! window of the expression, never the whole of a long input.

mod common;

use std::path::Path;

use floatsim::control::controller::vocabulary;
use floatsim::control::stack::parse;

/// `floatsim run` for 10 ms with `--stack` (or a config file) and `--out`.
fn run_stack(stack: &str, out: &Path) -> std::process::Output {
    common::floatsim(&[
        "run",
        "--stack",
        stack,
        "--duration",
        "0.01",
        "--no-images",
        "--out",
        out.to_str().unwrap(),
    ])
}

fn assert_refused(o: &std::process::Output, out: &Path, message: &str) {
    assert_eq!(common::stderr(o), message);
    assert_eq!(common::exit_code(o), 1);
    assert!(!out.exists(), "a refused run left {}", out.display());
}

#[test]
fn seventeen_thousand_chained_weights_are_refused_by_length_not_a_crash() {
    let tmp = common::tempdir();
    let stack = format!("{}VS << JOINTS", "1*".repeat(17_000));
    let out = tmp.path().join("run");
    let o = run_stack(&stack, &out);
    assert_refused(
        &o,
        &out,
        "floatsim: error: stack expression of 34012 bytes is longer than the 4096 accepted\n",
    );

    // The same from a config file, where the stack is one string among other keys.
    let cfg = tmp.path().join("long.toml");
    std::fs::write(&cfg, format!("stack = \"{stack}\"\nduration = 0.01\n")).unwrap();
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_refused(
        &o,
        &out,
        "floatsim: error: stack expression of 34012 bytes is longer than the 4096 accepted\n",
    );
}

#[test]
fn a_long_chain_of_constraints_in_a_config_file_is_refused_without_echoing_it() {
    let tmp = common::tempdir();
    let cfg = tmp.path().join("chain.toml");
    let stack = format!("VS{}", " << JOINTS".repeat(3000));
    std::fs::write(&cfg, format!("stack = \"{stack}\"\n")).unwrap();
    let out = tmp.path().join("run");
    let o = common::floatsim(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_refused(
        &o,
        &out,
        "floatsim: error: stack expression of 30002 bytes is longer than the 4096 accepted\n",
    );

    // Within the length cap the chain parses to its first real fault, shown in a window.
    let stack = format!("VS{}", " << JOINTS".repeat(400));
    let o = run_stack(&stack, &out);
    assert_refused(
        &o,
        &out,
        "floatsim: error: duplicate constraint 'JOINTS' (first used at position 6) at position 16 in stack expression:\n  \
         VS << JOINTS << JOINTS << JOINTS << JOINTS << JOINTS << JOINTS << JOINTS << JOINTS…\n                  ^^^^^^\n",
    );
    assert!(common::stderr(&o).len() < 300, "the error echoes the input");
}

#[test]
fn brackets_deeper_than_64_are_refused_at_the_65th() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let deep = format!("{}VS{} << JOINTS", "(".repeat(65), ")".repeat(65));
    let o = run_stack(&deep, &out);
    assert_refused(
        &o,
        &out,
        &format!(
            "floatsim: error: parentheses nested deeper than 64 at position 64 in stack expression:\n  …{}VS{}…\n{}^\n",
            "(".repeat(61),
            ")".repeat(58),
            " ".repeat(63)
        ),
    );
    // 64 deep is allowed and runs.
    let ok = format!("{}VS{} << JOINTS", "(".repeat(64), ")".repeat(64));
    let o = run_stack(&ok, &out);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert_eq!(common::summary(&out)["stack"], "VS << JOINTS");
}

#[test]
fn a_thousand_chained_weights_within_the_cap_run_as_one_weight() {
    let tmp = common::tempdir();
    let out = tmp.path().join("run");
    let stack = format!("{}VS << JOINTS", "1*".repeat(1000));
    let o = run_stack(&stack, &out);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert_eq!(common::summary(&out)["stack"], "VS << JOINTS");
}

/// Parses each case on a thread with `stack_kb` of stack; a parser that needed more would
/// overflow it (and abort the test). Returns the length of each error message.
fn parse_on_a_small_stack(cases: Vec<String>, stack_kb: usize) -> Vec<Option<usize>> {
    for c in &cases {
        assert!(c.len() <= 4096, "a case of {} bytes", c.len());
    }
    std::thread::Builder::new()
        .stack_size(stack_kb * 1024)
        .spawn(move || {
            let v = vocabulary();
            cases
                .iter()
                .map(|c| parse(c, &v).err().map(|e| e.to_string().len()))
                .collect()
        })
        .unwrap()
        .join()
        .expect("the parser returned")
}

#[test]
fn the_parser_needs_no_stack_for_the_longest_chains() {
    // Chains as long as the length cap allows, on a 64 kB stack: the parser loops over weights,
    // `+`, `/` and `<<`, so their length costs no stack.
    let chains = vec![
        format!("{}VS", "1*".repeat(2000)),
        format!("VS{}", " + 0*P".repeat(580)),
        format!("VS{}", " / P".repeat(1000)),
        format!("VS{}", " << CMC".repeat(580)),
        "*".repeat(4096),
        "1e308*".repeat(680),
    ];
    // Brackets recurse, but never deeper than 64: the longest bracket inputs fit in 512 kB
    // (a quarter of a Rust thread's default stack).
    let brackets = vec![
        "(".repeat(4096),
        ")".repeat(4096),
        format!("{}VS{}", "(".repeat(64), ")".repeat(64)),
        "(VS)".repeat(1024),
    ];
    for errors in [
        parse_on_a_small_stack(chains, 64),
        parse_on_a_small_stack(brackets, 512),
    ] {
        for len in errors.into_iter().flatten() {
            assert!(len < 400, "an error message of {len} bytes");
        }
    }
}
