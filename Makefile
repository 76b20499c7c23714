# surgsync: `make demo` and `make test` do all of their own set-up (Debian packages, workspace, build).
SHELL := /bin/bash
export PATH := /usr/bin:/bin:/usr/sbin:/sbin:$(PATH)

.PHONY: all deps build test demo bench clean

all: build

deps:
	@bash scripts/install_deps.sh

build: deps
	@bash scripts/build.sh

test: build
	@bash scripts/run_tests.sh

demo: build
	@bash scripts/demo.sh

bench: build
	@bash scripts/bench.sh

clean:
	rm -rf build/ws
