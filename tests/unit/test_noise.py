"""The trial's sensor noise cores (#15), on synthetic images and angles."""

import numpy as np

from drake_mmimit.perception.noise import PixelNoiseTable, add_encoder_noise, tick_rng


def test_pixel_noise_has_its_std_keeps_alpha_clips_and_is_new_each_frame():
    dut = PixelNoiseTable((240, 320, 3), std=2.0, seed=4)
    image = np.full((240, 320, 4), 128, np.uint8)
    image[:20] = 255  # saturated rows stay in range
    a, b = np.zeros_like(image), np.zeros_like(image)
    dut.apply(image, tick_rng(9, 1.0, 0.1), a)
    dut.apply(image, tick_rng(9, 1.1, 0.1), b)
    noise = a[20:, :, :3].astype(float) - 128
    assert abs(noise.std() - 2.0) < 0.05 and abs(noise.mean()) < 0.05
    assert a[:20].max() == 255 and np.all(a[..., 3] == image[..., 3])
    frame_to_frame = np.corrcoef(noise.ravel(), b[20:, :, :3].astype(float).ravel() - 128)[0, 1]
    assert abs(frame_to_frame) < 0.02  # another frame, other noise
    again = np.zeros_like(image)
    dut.apply(image, tick_rng(9, 1.0, 0.1), again)
    assert np.array_equal(a, again)  # the same tick, the same noise


def test_pixel_noise_of_another_seed_differs():
    image = np.full((24, 32, 4), 100, np.uint8)
    a, b = np.zeros_like(image), np.zeros_like(image)
    PixelNoiseTable((24, 32, 3), 3.0, seed=1).apply(image, tick_rng(0, 0.0, 0.1), a)
    PixelNoiseTable((24, 32, 3), 3.0, seed=2).apply(image, tick_rng(0, 0.0, 0.1), b)
    assert not np.array_equal(a, b)


def test_encoder_noise_has_its_std_and_repeats_at_one_instant():
    q = np.linspace(-1, 1, 7)
    draws = np.empty((4000, 7))
    for k in range(len(draws)):
        add_encoder_noise(q, 0.01, tick_rng(3, k * 1e-3, 1e-3), draws[k])
    assert abs((draws - q).std() - 0.01) < 5e-4
    one, two = np.empty(7), np.empty(7)
    add_encoder_noise(q, 0.01, tick_rng(3, 0.25, 1e-3), one)
    add_encoder_noise(q, 0.01, tick_rng(3, 0.25 + 1e-5, 1e-3), two)  # the same 1 ms reading
    assert np.array_equal(one, two)
