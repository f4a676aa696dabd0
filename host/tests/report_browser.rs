//! `report.html` of a real small run, opened in a real headless Chromium: the page
//! renders (a screenshot with many colours), every picture decodes (the page's own
//! check, read from the dumped DOM), the browser logs no console error, and the
//! DOM holds the summary table with the baselines.
//!
//! Without Chromium the test is skipped with a notice, except under `CI=true`,
//! where it fails (CI installs it: scripts/ci/install_chromium.sh).

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;
use common::{plugins, root};

fn navlab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_navlab"))
        .arg("--scenes")
        .arg(root().join("scenes"))
        .arg("--plugin-dir")
        .arg(plugins())
        .args(args)
        .output()
        .expect("start navlab")
}

fn ok(args: &[&str]) -> Output {
    let o = navlab(args);
    assert!(
        o.status.success(),
        "navlab {args:?} failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// The first Chromium on PATH.
fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    for name in ["chromium", "chromium-browser", "google-chrome"] {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Runs Chromium headless on `page` with `args`, in a profile of its own.
fn browse(chromium: &Path, profile: &Path, args: &[&str], page: &Path) -> Output {
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-extensions",
            "--hide-scrollbars",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(url)
        .output()
        .expect("start chromium")
}

/// The text of `#report-check` in a dumped DOM.
fn check_text(dom: &str) -> String {
    let start = dom
        .find("id=\"report-check\"")
        .unwrap_or_else(|| panic!("no #report-check in the DOM:\n{dom}"));
    let rest = &dom[start..];
    let open = rest.find('>').unwrap() + 1;
    let close = rest.find("</p>").unwrap();
    rest[open..close].to_string()
}

/// The page's console messages from Chromium's log (`…:CONSOLE:…] "message",
/// source: …`). Chromium logs every level as INFO there, and the page itself
/// writes nothing to the console, so any message is a problem: a script error, a
/// load the Content-Security-Policy blocked, a failed resource.
fn console_messages(stderr: &str) -> Vec<String> {
    stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(String::from)
        .collect()
}

#[test]
fn report_renders_in_a_real_browser() {
    let Some(chromium) = chromium() else {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!(
                "Chromium is not installed, and CI=true: the report's browser test cannot run \
                 (install it with scripts/ci/install_chromium.sh)"
            );
        }
        eprintln!(
            "skipping report_renders_in_a_real_browser: no chromium on PATH \
             (apt-get install chromium)"
        );
        return;
    };
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report_browser");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("run");
    let exp = root().join("tests/fixtures/scripts/experiments/small.rhai");
    let run = ok(&[
        "run",
        exp.to_str().unwrap(),
        "--episodes",
        "2",
        "--jobs",
        "2",
        "--bootstrap",
        "200",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    let page = out.join("report.html");
    assert!(page.is_file(), "navlab run wrote no report.html:\n{stderr}");
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "the page names an address: it must be self-contained"
    );
    let pictures = html.matches("<img src=\"data:image/png;base64,").count();
    assert!(pictures >= 1, "no episode picture on the page:\n{stderr}");
    let saved = std::fs::read_dir(out.join("report"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "png"))
        .count();
    assert_eq!(saved, pictures, "report/ keeps one PNG per picture");
    assert!(
        !html.contains("re-run differs"),
        "a re-run did not reproduce its logged record:\n{stderr}"
    );

    // The screenshot: the page drew something, and its top (header and summary
    // table) is not one flat colour.
    let profile = dir.join("profile");
    let shot = dir.join("report.png");
    let o = browse(
        &chromium,
        &profile,
        &[
            &format!("--screenshot={}", shot.display()),
            "--window-size=1280,2000",
        ],
        &page,
    );
    assert!(
        shot.is_file(),
        "chromium wrote no screenshot:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let img = image::open(&shot).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (1280, 2000));
    let colours: HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(
        colours.len() > 100,
        "the screenshot has only {} colours: the page did not render",
        colours.len()
    );
    let top: HashSet<[u8; 3]> = (0..400)
        .flat_map(|y| (0..1280).map(move |x| (x, y)))
        .map(|(x, y)| img.get_pixel(x, y).0)
        .collect();
    assert!(top.len() > 10, "the top of the page is blank");

    // The DOM after load: the page's picture check passed, the tables are there.
    let o = browse(
        &chromium,
        &profile,
        &[
            "--dump-dom",
            "--virtual-time-budget=5000",
            "--enable-logging=stderr",
            "--v=0",
        ],
        &page,
    );
    let dom = String::from_utf8_lossy(&o.stdout);
    let log = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        check_text(&dom),
        format!("report check: ok, {pictures} images decoded"),
        "browser log:\n{log}"
    );
    assert!(dom.contains("<table id=\"summary\">"), "{dom}");
    for b in ["nslam", "random"] {
        assert!(
            dom.contains(&format!("<tr data-baseline=\"{b}\">")),
            "no summary row of `{b}`"
        );
    }
    assert!(dom.contains("<table id=\"paired\">") && dom.contains("<table id=\"failures\">"));
    assert!(dom.matches("<svg").count() >= 2, "the charts are missing");
    let errors = console_messages(&log);
    assert!(
        errors.is_empty(),
        "console messages:\n{}",
        errors.join("\n")
    );

    // The checks can fail: a page with a broken picture and an external image
    // is caught by both the page's check and the console.
    let broken = dir.join("broken.html");
    let bad = html.replacen(
        "<img src=\"data:image/png;base64,",
        "<img src=\"data:image/png;base64,AAAA",
        1,
    );
    let bad = bad.replacen(
        "</body>",
        "<img src=\"file:///nonexistent.png\" alt=\"outside\"></body>",
        1,
    );
    std::fs::write(&broken, bad).unwrap();
    let o = browse(
        &chromium,
        &profile,
        &[
            "--dump-dom",
            "--virtual-time-budget=5000",
            "--enable-logging=stderr",
            "--v=0",
        ],
        &broken,
    );
    let text = check_text(&String::from_utf8_lossy(&o.stdout));
    assert!(
        text.starts_with(&format!(
            "report check: 2 of {} images did not decode",
            pictures + 1
        )),
        "{text}"
    );
    assert!(
        !console_messages(&String::from_utf8_lossy(&o.stderr)).is_empty(),
        "the blocked load left no console error:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );

    // The same folder through `navlab report`: the same tables, pictures again.
    let o = ok(&["report", out.to_str().unwrap(), "--bootstrap", "200"]);
    let again = std::fs::read_to_string(&page).unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("report.html"), "{err}");
    assert_eq!(
        again.matches("<img src=\"data:image/png;base64,").count(),
        pictures,
        "{err}"
    );
    let table = |h: &str| {
        let s = h.find("<table id=\"summary\">").unwrap();
        h[s..s + h[s..].find("</table>").unwrap()].to_string()
    };
    assert_eq!(table(&again), table(&html));
    assert!(!again.contains("differ from summary.csv"), "{err}");

    // An experiment that moved away: the page still renders, saying why it has
    // no pictures, and the pictures of the earlier report are gone.
    let moved = dir.join("moved");
    std::fs::create_dir_all(&moved).unwrap();
    for f in ["episodes.jsonl", "run.toml", "summary.csv", "summary.md"] {
        std::fs::copy(out.join(f), moved.join(f)).unwrap();
    }
    let identity = std::fs::read_to_string(out.join("identity.toml")).unwrap();
    let exp_path = exp.canonicalize().unwrap().display().to_string();
    assert!(identity.contains(&exp_path), "{identity}");
    std::fs::write(
        moved.join("identity.toml"),
        identity.replace(&exp_path, "/nonexistent/small.rhai"),
    )
    .unwrap();
    let o = ok(&["report", moved.to_str().unwrap(), "--bootstrap", "200"]);
    let html = std::fs::read_to_string(moved.join("report.html")).unwrap();
    assert!(
        html.contains("No thumbnails: the episodes cannot be re-run")
            && html.contains("/nonexistent/small.rhai"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(html.contains("<table id=\"summary\">"));
    assert_eq!(table(&html), table(&again));

    // Not a run folder: refused, naming what is missing.
    let o = navlab(&["report", dir.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("has no episodes.jsonl: is it a navlab run output folder?"),
        "{err}"
    );
}
