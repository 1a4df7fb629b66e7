//! Writes the seed corpora of the three targets into `corpus/<target>/`
//! (run from `fuzz/`: `cargo run --release --example make_seeds`). The
//! files are deterministic: rerunning rewrites the same bytes (for the
//! same hsa-assess: `seed-model.json` is what its `to_json` writes).

use std::fs;
use std::path::Path;

use hsa_fuzz::{fit_model, pair_bytes, synthetic_run};

fn write(target: &str, name: &str, bytes: &[u8]) {
    let folder = Path::new("corpus").join(target);
    fs::create_dir_all(&folder).unwrap();
    fs::write(folder.join(name), bytes).unwrap();
}

fn main() {
    hsa_fuzz::one_thread();

    // model_file: the real model file and corrupted variants of it
    let model = fit_model();
    let json = model.to_json().unwrap();
    write("model_file", "seed-model.json", json.as_bytes());
    let compact = serde_compact(&json);
    write("model_file", "seed-model-compact.json", compact.as_bytes());
    let unsupported = hsa_assess::model_file::VERSION + 1;
    let variants: [(&str, String); 8] = [
        ("seed-truncated.json", json[..json.len() / 2].to_string()),
        (
            "seed-version-unsupported.json",
            set_version(&json, unsupported),
        ),
        (
            "seed-window-3.json",
            json.replacen("\"window\": 50", "\"window\": 3", 1),
        ),
        (
            "seed-order-5.json",
            json.replacen("\"order\": 3", "\"order\": 5", 1),
        ),
        (
            "seed-lags-0.json",
            json.replacen("\"output_lags\": 2", "\"output_lags\": 0", 1),
        ),
        (
            "seed-width-neg.json",
            json.replacen("\"width\": ", "\"width\": -", 1),
        ),
        (
            "seed-shape-neg.json",
            json.replacen("\"shape\": ", "\"shape\": -", 1),
        ),
        (
            "seed-unknown-field.json",
            json.replacen('{', "{\"extra\": 0,", 1),
        ),
    ];
    for (name, text) in variants {
        if text == json {
            // the model file no longer has what this variant changes
            eprintln!("make_seeds: {name} would equal the model file; not written");
            continue;
        }
        write("model_file", name, text.as_bytes());
    }

    // stream_push: the synthetic run as f64 pairs, clean and damaged
    let (r, y) = synthetic_run(400, 0.3);
    write("stream_push", "seed-run-400", &pair_bytes(&r, &y));
    let (r2, y2) = synthetic_run(160, 0.2);
    write("stream_push", "seed-run-160-slower", &pair_bytes(&r2, &y2));
    let (mut r3, mut y3) = (r[..160].to_vec(), y[..160].to_vec());
    y3[60] = f64::NAN;
    r3[110] = f64::INFINITY;
    y3[111] = 5e-324;
    r3[130] = 1e300;
    write("stream_push", "seed-run-160-bad", &pair_bytes(&r3, &y3));
    write(
        "stream_push",
        "seed-zeros-100",
        &pair_bytes(&[0.0; 100], &[0.0; 100]),
    );

    // sample_line: headers and data lines
    let lines: [(&str, &str); 5] = [
        ("seed-ry", "r,y\n0.01,0.02\n-0.5,1e-3\n"),
        (
            "seed-try",
            "t,r,y\n0.0,0.1,0.09\n0.1,nan,inf\n0.2,abc,1\n0.3,0.1\n",
        ),
        (
            "seed-simulate",
            "t,r,y,x,force,current\r\n0,0.1,0.2,0.3,4,5\r\n0.1,0.1,0.2,0.3,4,5,6\r\n",
        ),
        ("seed-spaced", " T , R ,Y\r\n 1 , 2 , 3 \r\n"),
        ("seed-headerless", "0.1,0.2\n0.3,-0.4\n,\n"),
    ];
    for (name, text) in lines {
        write("sample_line", name, text.as_bytes());
    }
}

/// The file with its `"version": N` set to `version`.
fn set_version(json: &str, version: u32) -> String {
    let key = "\"version\": ";
    let Some(start) = json.find(key).map(|i| i + key.len()) else {
        return json.to_string();
    };
    let digits = json[start..].bytes().take_while(u8::is_ascii_digit).count();
    format!("{}{version}{}", &json[..start], &json[start + digits..])
}

/// The JSON without indentation (a second shape of the same file).
fn serde_compact(json: &str) -> String {
    let mut out = String::with_capacity(json.len());
    let mut in_string = false;
    let mut escaped = false;
    for c in json.chars() {
        if in_string {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
        } else if c == '"' {
            in_string = true;
            out.push(c);
        } else if !c.is_whitespace() {
            out.push(c);
        }
    }
    out
}
