"""Bad input raises a clear Python exception (never a crash)."""

import numpy as np
import pytest

import obscura

CAMERA = obscura.Camera.from_colmap("PINHOLE 100 100 100 100 50 50")


def test_wrong_dtype_is_a_type_error_naming_the_argument():
    with pytest.raises(TypeError, match=r"points2D: expected a float array of shape \(N, 2\), got dtype <U1"):
        obscura.estimate_absolute_pose(CAMERA, np.array([["a", "b"]]), np.zeros((1, 3)))
    with pytest.raises(TypeError, match="points3D"):
        obscura.estimate_absolute_pose(CAMERA, np.zeros((1, 2)), None)
    with pytest.raises(TypeError, match="uint8 image"):
        obscura.obfuscate(np.zeros((10, 10), np.float32), "blur")
    with pytest.raises(TypeError, match="image: expected a uint8 image"):
        obscura.extract("not an image")


def test_wrong_shape_is_a_value_error_naming_the_argument():
    with pytest.raises(ValueError, match=r"points: expected shape \(3,\), got \(4,\)"):
        obscura.Rigid3d().transform(np.zeros(4))
    with pytest.raises(ValueError, match=r"image: .* got shape \(10, 10, 2\)"):
        obscura.obfuscate(np.zeros((10, 10, 2), np.uint8), "blur")
    with pytest.raises(ValueError, match=r"qvec: expected shape \(4,\)"):
        obscura.Rigid3d([1, 0, 0], [0, 0, 0])


def test_missing_files_raise_the_library_message_with_the_path(tmp_path):
    missing = tmp_path / "nothing.jpg"
    with pytest.raises(obscura.Error, match="nothing.jpg"):
        obscura.read_image(str(missing))
    with pytest.raises(obscura.Error, match="nothing.map"):
        obscura.Localizer(str(tmp_path / "nothing.map"))
    with pytest.raises(obscura.Error, match="nothing.h5"):
        obscura.read_hloc_features(str(tmp_path / "nothing.h5"), "a.jpg")


def test_unknown_names_and_parameters_raise_the_library_message():
    image = np.zeros((16, 16, 3), np.uint8)
    with pytest.raises(obscura.Error, match="no-such-method"):
        obscura.obfuscate(image, "no-such-method")
    with pytest.raises(obscura.Error, match="ksize"):
        obscura.obfuscate(image, "blur", ksize="large")
    with pytest.raises(obscura.Error, match="colour"):
        obscura.obfuscate(image, "blur", colour=1)
    with pytest.raises(obscura.Error, match="no-such-extractor"):
        obscura.extract(image, "no-such-extractor")
    with pytest.raises(obscura.Error):
        obscura.decode_image(b"not an image at all")


def test_a_raising_progress_callback_surfaces_after_the_call(tmp_path, fountain):
    def progress(done, total):
        raise KeyboardInterrupt("stop")

    with pytest.raises(KeyboardInterrupt, match="stop"):
        obscura.Map.build(str(fountain / "images"), str(fountain / "sparse"), str(tmp_path / "m.map"),
                          retrieval="none", exclude=[f"{i:04d}.jpg" for i in range(2, 11)], progress=progress)
