# Entry points. Each one runs tools/setup.sh first (idempotent, fast when nothing changed).
# tools/env.sh finds the project root through BASH_SOURCE, so recipes run in bash.
SHELL := /bin/bash
.PHONY: demo test lint setup bench

setup:
	tools/setup.sh

# The README's second command: every test of the workspace, ROS graph tests included.
test: setup
	. tools/env.sh && cargo test --workspace --release

lint: setup
	. tools/env.sh && cargo fmt --all -- --check && cargo clippy --workspace --all-targets --release -- -D warnings

demo:
	./arlight demo --out out/demo
