# railcat developer entry points. `make run` and `make test` bootstrap .venv on first use.

PYTHON3 ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip --disable-pip-version-check
PACKAGES := catenary_sim vehicle_track_sim contact_coupler
PACKAGE_META := $(foreach p,$(PACKAGES),src/$(p)/setup.py src/$(p)/setup.cfg src/$(p)/package.xml)
# The stamp lives inside .venv so that deleting .venv also forgets the install.
STAMP := $(VENV)/.railcat-installed
# Debian packages the tests need: the Vulkan software renderer for headless Rerun screenshots,
# and Chromium for the web viewer's test in a browser.
SYSTEM_PACKAGES := mesa-vulkan-drivers chromium
SYSTEM_STAMP := $(VENV)/.railcat-system-deps

SCENARIO ?= en50318-2002-300
OUT ?= recordings/default

.PHONY: venv system-deps run test validate bench clean

venv: system-deps $(STAMP)

# Installs the Debian packages only when dpkg says one is missing (needs root, as on CI).
system-deps: $(SYSTEM_STAMP)

$(SYSTEM_STAMP):
	@if command -v dpkg >/dev/null && ! dpkg -s $(SYSTEM_PACKAGES) >/dev/null 2>&1; then \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
	    apt-get install -y -qq --no-install-recommends $(SYSTEM_PACKAGES); fi
	@mkdir -p $(VENV) && touch $@

$(STAMP): requirements.txt $(PACKAGE_META)
	test -x $(PY) || $(PYTHON3) -m venv $(VENV)
	$(PIP) install -q -r requirements.txt
	$(PIP) install -q --no-deps --no-build-isolation $(foreach p,$(PACKAGES),-e src/$(p))
	touch $@

run: venv
	$(VENV)/bin/railcat run $(SCENARIO) --out $(OUT) --graph --record --rerun save

test: venv
	$(PY) -m pytest -q tests

validate: venv
	$(VENV)/bin/railcat validate

bench: venv
	$(VENV)/bin/railcat bench

# Removes build outputs and caches; keeps .venv (slow to rebuild) and recordings/.
clean:
	rm -rf ros_ws/build ros_ws/install ros_ws/log out .pytest_cache
	find src tests -depth \( -name __pycache__ -o -name '*.egg-info' \) -exec rm -rf {} +
