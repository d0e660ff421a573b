"""privacy_report on a folder: the calibrated attacker reads words on the original, fewer behind a strong blur."""

import json
import shutil

import obscura


def test_privacy_report_measures_each_scheme_and_writes_its_files(tmp_path, models, fountain):
    photos = tmp_path / "photos"
    photos.mkdir()
    shutil.copy(fountain / "images" / "0000.jpg", photos / "0000.jpg")
    calls = []
    report = obscura.privacy_report(str(photos), str(tmp_path / "out"), methods=["original", "blur(ksize=41)"],
                                    max_side=768, words=8, models_dir=str(models),
                                    progress=lambda done, total: calls.append((done, total)))
    assert calls[-1] == (2, 2)
    assert report["images"] == ["0000.jpg"]
    original, blur = report["methods"]
    assert original["text"]["rendered"] == blur["text"]["rendered"] == 8
    # Half the words lie on surfaces in perspective, which the old whole-image attacker
    # ("text") mostly misses; the calibrated one is the measure.
    assert original["text_calibrated"]["exact_fraction"] >= 0.5
    assert blur["text_calibrated"]["exact_fraction"] < original["text_calibrated"]["exact_fraction"]
    assert json.loads((tmp_path / "out" / "privacy.json").read_text())["methods"][1]["name"] == blur["name"]
    assert (tmp_path / "out" / "privacy.html").is_file()
