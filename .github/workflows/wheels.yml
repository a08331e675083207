# The release build of orientkit: the orientkit_native wheels for every platform Blender ships
# for, built by cibuildwheel with each platform's own compiler (MSVC on Windows, Apple Clang on
# macOS, GCC in the manylinux_2_28 images) from pyproject.toml's [tool.cibuildwheel] (CPython
# 3.11, 3.13 and 3.14), tests/python run against each wheel, the C++ unit tests built with MSVC and
# Apple Clang, and one Blender extension zip per platform from Blender's own
# `extension build --split-platforms`. The Linux machines that develop orientkit build and check
# what they can without this (`make cross`, `make test-cross`; see README.md).
#   On Linux a second cibuildwheel run adds the cp312-abi3 wheel (scikit-build-core's
# wheel.py-api=cp312; nanobind's STABLE_ABI module), which pip takes on CPython 3.12 and every
# later one, and tests it in 3.12, 3.13 and 3.14 (cibuildwheel builds cp312 and reuses that wheel
# for the later ones). It is a run of its own because within one run cibuildwheel would skip the
# cp313 and cp314 builds the abi3 wheel covers, and the package index keeps those per-version
# wheels: the extension zips are made from the published wheels, and Blender's installer refuses
# an extension holding an abi3 wheel beside the cp311 one (docs/blender-chroots.md).
#   Runners and actions: the macOS x86_64 wheels on the Intel runner macos-15-intel (macos-13 is
# retired), every action at a major that runs on node24 (node20 is being removed), cibuildwheel at
# the version requirements.txt pins for the local check. tests/cross/test_ci_config.py checks this
# file with actionlint (no findings) and against GitHub's workflow schema (`make test-ci-config`).
name: wheels

# release.yml calls it on a version tag.
on:
  pull_request:
  workflow_dispatch:
  workflow_call:

permissions:
  contents: read

jobs:
  wheels:
    name: wheels ${{ matrix.platform }} (${{ matrix.os }})
    runs-on: ${{ matrix.os }}
    strategy:
      fail-fast: false
      matrix:
        include:
          - { os: ubuntu-24.04, platform: linux, archs: x86_64 }
          - { os: ubuntu-24.04-arm, platform: linux, archs: aarch64 }
          - { os: windows-2022, platform: windows, archs: AMD64 }
          - { os: macos-14, platform: macos, archs: arm64 }
          - { os: macos-15-intel, platform: macos, archs: x86_64 }
    steps:
      - uses: actions/checkout@v7
      - uses: pypa/cibuildwheel@v4.3.5
        env:
          CIBW_PLATFORM: ${{ matrix.platform }}
          CIBW_ARCHS: ${{ matrix.archs }}
        with:
          output-dir: wheelhouse
      - name: the cp312-abi3 wheel
        if: matrix.platform == 'linux'
        uses: pypa/cibuildwheel@v4.3.5
        env:
          CIBW_PLATFORM: ${{ matrix.platform }}
          CIBW_ARCHS: ${{ matrix.archs }}
          CIBW_BUILD: "cp312-* cp313-* cp314-*"
          CIBW_CONFIG_SETTINGS: "wheel.py-api=cp312"
        with:
          output-dir: wheelhouse
      - uses: actions/upload-artifact@v7
        with:
          name: wheels-${{ matrix.platform }}-${{ matrix.archs }}
          path: wheelhouse/*.whl

  cpp-tests:
    name: C++ tests (${{ matrix.os }})
    runs-on: ${{ matrix.os }}
    strategy:
      fail-fast: false
      matrix:
        os: [windows-2022, macos-14]
    steps:
      - uses: actions/checkout@v7
      - name: Eigen and GoogleTest (vcpkg)
        if: runner.os == 'Windows'
        run: vcpkg install eigen3:x64-windows gtest:x64-windows
      - name: Eigen and GoogleTest (Homebrew)
        if: runner.os == 'macOS'
        run: brew install eigen googletest
      - name: Configure
        shell: bash
        run: |
          extra=()
          if [ "$RUNNER_OS" = Windows ]; then
            extra=(-DCMAKE_TOOLCHAIN_FILE="$VCPKG_INSTALLATION_ROOT/scripts/buildsystems/vcpkg.cmake")
          fi
          cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DORIENTKIT_BUILD_PYTHON=OFF "${extra[@]}"
      - name: Build
        run: cmake --build build --config Release -j 3
      - name: Test
        run: ctest --test-dir build -C Release --output-on-failure

  extension:
    name: Blender extension zips
    needs: wheels
    runs-on: ubuntu-24.04
    env:
      BLENDER: blender-4.2.9-linux-x64
    steps:
      - uses: actions/checkout@v7
      - uses: actions/setup-python@v7
        with:
          python-version: "3.11"
      - uses: actions/download-artifact@v8
        with:
          pattern: wheels-*
          path: wheels
          merge-multiple: true
      - name: Blender
        run: |
          curl -fsSL -o blender.tar.xz \
            "https://download.blender.org/release/Blender4.2/$BLENDER.tar.xz"
          tar -xJf blender.tar.xz
      - name: One extension zip per platform
        run: |
          # The all-platform zip of tools/package.py (its manifest lists every platform and
          # wheel), unpacked, is the source Blender splits by platform.
          python tools/package.py --wheels wheels --out dist-all
          mkdir source && cd source && unzip -q ../dist-all/orientkit-*[0-9].zip && cd ..
          "$BLENDER/blender" --command extension build --split-platforms \
            --source-dir source --output-dir dist
          for zip in dist/*.zip; do
            "$BLENDER/blender" --command extension validate "$zip"
          done
      - uses: actions/upload-artifact@v7
        with:
          name: extension-zips
          path: dist/*.zip
