//! `report.html` in headless Chromium (Debian's `chromium`): the page loads, its DOM holds
//! every figure as parsed SVG and both tables, and it logs no console error. Skipped, saying
//! so, where Chromium is not installed (`.ci/run` installs it).

use std::process::Command;

use super::complete::reported;

fn chromium() -> Option<&'static str> {
    ["chromium", "chromium-browser"].into_iter().find(|c| Command::new(c).arg("--version").output().is_ok_and(|o| o.status.success()))
}

#[test]
fn the_page_loads_in_headless_chromium() {
    let Some(chrome) = chromium() else {
        eprintln!("SKIPPED: headless Chromium is not installed (Debian package `chromium`); report.html was not loaded in a browser");
        return;
    };
    let page = reported().join("report.html");
    let o = Command::new(chrome)
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0", "--dump-dom"])
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    assert!(o.status.success(), "chromium: {}", String::from_utf8_lossy(&o.stderr));
    let dom = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    let console: Vec<&str> = err.lines().filter(|l| l.contains("CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:?}");
    let figures = std::fs::read_dir(reported().join("figures")).unwrap().filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "svg")).count();
    assert_eq!(dom.matches("<figure").count(), figures);
    // Parsed SVG: the browser's DOM holds the drawing's elements, not the text.
    assert!(dom.matches("<svg").count() == figures && dom.matches("<polyline").count() + dom.matches("<path").count() > figures, "{}", &dom[..dom.len().min(2000)]);
    assert_eq!(dom.matches("<table").count(), 2);
    assert!(dom.trim_end().ends_with("</html>"));
}
