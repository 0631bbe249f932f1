//! The cluster path: the image deploy/Containerfile builds is the one the Kubernetes manifests run,
//! its runtime stage holds only the binary, and the manifests are valid Kubernetes objects:
//! checked against the Kubernetes schema offline with `kubernetes-validate` (which `.ci/run`
//! installs in its virtualenv and asks for with `LSMS_K8S_VALIDATE=1`), and always for the keys a
//! Job needs.
use std::path::Path;
use std::process::Command;

fn read(p: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(p)).unwrap()
}

/// The image tag the Containerfile documents (`-t NAME`).
fn containerfile_tag(text: &str) -> String {
    let k = text
        .find(" -t ")
        .expect("the Containerfile says how to build it, with -t NAME");
    text[k + 4..].split_whitespace().next().unwrap().to_string()
}

#[test]
fn the_manifests_run_the_image_the_containerfile_builds() {
    let cf = read("deploy/Containerfile");
    let tag = containerfile_tag(&cf);
    assert!(tag.starts_with("lsms:"), "{tag}");
    // Two stages; the last one copies only the binary from the build stage.
    let froms: Vec<&str> = cf.lines().filter(|l| l.starts_with("FROM ")).collect();
    assert_eq!(froms.len(), 2, "{froms:?}");
    assert!(froms[0].contains(" AS build"), "{froms:?}");
    let runtime = &cf[cf.rfind("\nFROM ").unwrap()..];
    let copies: Vec<&str> = runtime.lines().filter(|l| l.starts_with("COPY")).collect();
    assert_eq!(
        copies,
        ["COPY --from=build /usr/local/bin/lsms /usr/local/bin/lsms"]
    );
    assert!(runtime.contains("ENTRYPOINT [\"lsms\"]"));
    // The build's Rust is the workspace's rust-version.
    let cargo = read("Cargo.toml");
    let rv = cargo
        .lines()
        .find_map(|l| l.strip_prefix("rust-version = \""))
        .unwrap()
        .trim_end_matches('"');
    assert!(
        cf.contains(&format!("rust:{rv}-")),
        "the build stage uses Rust {rv}"
    );
    for file in ["deploy/k8s/montecarlo-job.yaml"] {
        let y = read(file);
        let images: Vec<&str> = y
            .lines()
            .filter_map(|l| l.trim().strip_prefix("image: "))
            .collect();
        assert!(!images.is_empty(), "{file}");
        for i in &images {
            assert_eq!(*i, tag, "{file}: runs {i}, the Containerfile builds {tag}");
        }
        // Every document is a Job with the keys it needs.
        for doc in y.split("\n---\n") {
            for key in [
                "apiVersion: batch/v1",
                "kind: Job",
                "metadata:",
                "name: ",
                "template:",
                "restartPolicy: Never",
                "containers:",
            ] {
                assert!(doc.contains(key), "{file}: a document without '{key}'");
            }
        }
    }
}

#[test]
fn the_manifests_validate_against_the_kubernetes_schema() {
    let wanted = std::env::var("LSMS_K8S_VALIDATE").is_ok_and(|v| v == "1");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy/k8s/montecarlo-job.yaml");
    let out = match Command::new("kubernetes-validate")
        .args(["--strict", "--quiet"])
        .arg(&file)
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            assert!(
                !wanted,
                "LSMS_K8S_VALIDATE=1 but kubernetes-validate cannot run: {e}"
            );
            eprintln!(
                "skipped: kubernetes-validate is not installed (pip install kubernetes-validate)"
            );
            return;
        }
    };
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    // And it does reject a Job with a misspelt key (the check can fail).
    let bad = std::env::temp_dir().join(format!("lsms-bad-job-{}.yaml", std::process::id()));
    std::fs::write(
        &bad,
        std::fs::read_to_string(&file)
            .unwrap()
            .replacen("completions:", "completionz:", 1),
    )
    .unwrap();
    let o = Command::new("kubernetes-validate")
        .args(["--strict", "--quiet"])
        .arg(&bad)
        .output()
        .unwrap();
    std::fs::remove_file(&bad).unwrap();
    assert!(
        !o.status.success(),
        "a misspelt key must fail the schema check"
    );
}
