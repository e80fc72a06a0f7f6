#pragma once
/// Image files: world photos in through OpenCV, images out through StripWriter (PNG, JPEG, TIFF).
#include <filesystem>
#include <string>

#include "ukfpano/core/image.hpp"

namespace ukfpano::media {

/// Any format OpenCV reads, as 8-bit RGBA (the file's alpha, else 255). InputError otherwise.
Rgba8Image readImage(const std::filesystem::path& path);

/// True for the extensions writeImage supports: .png, .jpg/.jpeg, .tif/.tiff.
bool isSupportedImagePath(const std::filesystem::path& path);

/// Writes atomically by extension. PNG and TIFF keep the alpha channel (0 = no frame covers
/// the pixel); JPEG has none, so its uncovered pixels show the black background only. `xmp`
/// is embedded in JPEG files (see photoSphereXmp).
void writeImage(const std::filesystem::path& path, const Rgba8Image& image, int jpeg_quality = 92,
                const std::string& xmp = "");

/// Photo Sphere XMP (Google's GPano namespace) for an equirectangular panorama that is the
/// whole sphere: 360-degree viewers open such a JPEG as a sphere.
std::string photoSphereXmp(int width, int height);

/// Area-averaging resize (OpenCV INTER_AREA), all four channels.
Rgba8Image resizeArea(const Rgba8Image& image, int width, int height);

/// The w x h region at (x, y). Contract: inside the image.
Rgba8Image crop(const Rgba8Image& image, int x, int y, int w, int h);

/// PSNR in dB over the RGB of pixels where `mask`'s alpha is non-zero; +inf if identical.
/// Sizes must match (contract).
double psnrWhereCovered(const Rgba8Image& image, const Rgba8Image& reference,
                        const Rgba8Image& mask);

}  // namespace ukfpano::media
