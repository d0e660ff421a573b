"""obfuscate() is the CLI's obfuscation: the same pixels and, encoded, the same bytes."""

import subprocess

import numpy as np
import pytest

import obscura


def test_method_list_names_every_method_with_its_parameters():
    methods = {m["name"]: m for m in obscura.list_methods()}
    assert {"original", "blur", "pixelize", "canny", "segment", "anonymize"} <= set(methods)
    assert "text-filter" in [p["name"] for p in methods["segment"]["params"]]
    assert methods["segment"]["privacy"] == "whole-image" and methods["blur"]["privacy"] == "none"


def test_keywords_resolve_to_the_methods_parameters():
    scheme = obscura.resolve_scheme("segment", render="borders", text_filter=True)
    assert "render=borders" in scheme and "text-filter=1" in scheme
    assert obscura.resolve_scheme("segment(render=borders,text-filter=1)") == scheme


def test_blur_keeps_size_and_changes_pixels():
    rng = np.random.default_rng(0)
    image = rng.integers(0, 256, (60, 80, 3), dtype=np.uint8)
    blurred = obscura.obfuscate(image, "blur", ksize=9)
    assert blurred.shape == image.shape and blurred.dtype == np.uint8
    assert np.abs(blurred.astype(int) - image).mean() > 10
    # A blur of a constant image is that constant.
    flat = np.full((40, 40, 3), 77, np.uint8)
    assert (obscura.obfuscate(flat, "blur", ksize=9) == 77).all()


def test_segment_borders_with_text_filter_equal_the_cli_byte_for_byte(tmp_path, fountain, models, cli):
    source = fountain / "images" / "0003.jpg"
    out = tmp_path / "cli"
    subprocess.run([str(cli), "--quiet", "--models-dir", str(models), "obfuscate", "-m", "segment", "--set",
                    "render=borders", "--set", "text-filter=1", "--out", str(out), str(source)],
                   check=True, capture_output=True)
    written = out / "0003.png"
    assert written.is_file()

    image = obscura.read_image(str(source))
    obfuscator = obscura.Obfuscator("segment", render="borders", text_filter=True, models_dir=str(models))
    result = obfuscator.apply(image, name="0003.jpg")
    assert result.two_valued and result.auto_format == "bilevel-png"
    assert result.image.shape == image.shape[:2] and set(np.unique(result.image)) <= {0, 255}
    assert np.array_equal(result.image, obscura.read_image(str(written)))
    assert obscura.encode_image(result.image, "bilevel-png") == written.read_bytes()
    # The one-call form gives the same image.
    same = obscura.obfuscate(image, "segment", render="borders", text_filter=True, name="0003.jpg",
                             models_dir=str(models))
    assert np.array_equal(same, result.image)
