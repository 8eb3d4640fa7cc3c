// Heightmap images through FreeImage, the library Gazebo 11's common::Image loads them with, so the
// pixel values (palette indices, channel order, PNG gamma) are the ones Gazebo sees.

#include <FreeImage.h>

#include <memory>
#include <mutex>

#include "loaders/gazebo/internal/heightmap.h"
#include "loaders/internal/load_inputs.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
// FreeImage reports load failures only through a process-wide callback.
thread_local std::string freeimage_message;

void keepFreeImageMessage(FREE_IMAGE_FORMAT /*format*/, const char* message)
{
  freeimage_message = message != nullptr ? message : "";
}

struct BitmapDeleter
{
  void operator()(FIBITMAP* bitmap) const { FreeImage_Unload(bitmap); }
};

bool isPowerOfTwo(unsigned int x)
{
  return x != 0 && (x & (x - 1)) == 0;
}

/// ignition::math::Color::Clamp() for a channel value >= 0, which common::Image::GetPixel
/// applies to raw 0-255 values: above 1 it divides by 255; 0 and 1 stay as they are.
float gazeboColorChannel(float value)
{
  return value > 1.0f ? value / 255.0f : value;
}

/// The three channels common::Image::GetPixel reports for an RGB(A) pixel: on a BGR build of
/// FreeImage (little-endian) it stores blue, green, red as "r, g, b", so R() is the pixel's blue.
void gazeboColor(const BYTE* pixel, float& r, float& g, float& b)
{
#if FREEIMAGE_COLORORDER == FREEIMAGE_COLORORDER_RGB
  r = gazeboColorChannel(pixel[FI_RGBA_RED]);
  g = gazeboColorChannel(pixel[FI_RGBA_GREEN]);
  b = gazeboColorChannel(pixel[FI_RGBA_BLUE]);
#else
  r = gazeboColorChannel(pixel[FI_RGBA_BLUE]);
  g = gazeboColorChannel(pixel[FI_RGBA_GREEN]);
  b = gazeboColorChannel(pixel[FI_RGBA_RED]);
#endif
}

std::string pixelType(FIBITMAP* bitmap)
{
  const FREE_IMAGE_TYPE type = FreeImage_GetImageType(bitmap);
  const std::string bits = std::to_string(FreeImage_GetBPP(bitmap)) + "-bit";
  switch (type)
  {
    case FIT_BITMAP:
      return bits + (FreeImage_GetColorType(bitmap) == FIC_RGB || FreeImage_GetColorType(bitmap) == FIC_RGBALPHA
                         ? " colour"
                         : " grey/palette");
    case FIT_UINT16:
    case FIT_INT16:
      return "16-bit grey";
    case FIT_RGB16:
      return "48-bit colour";
    case FIT_RGBA16:
      return "64-bit colour";
    default:
      return bits + " " + (type == FIT_FLOAT || type == FIT_RGBF || type == FIT_RGBAF ? "float" : "non-integer");
  }
}
}  // namespace

HeightmapRaster readHeightmapImage(const std::string& file)
{
  static std::once_flag once;
  std::call_once(once, [] { FreeImage_SetOutputMessage(keepFreeImageMessage); });

  // common::Image::Load picks FreeImage's loader by the file name: PNG, JPEG or BMP.
  const FREE_IMAGE_FORMAT format = FreeImage_GetFIFFromFilename(file.c_str());
  if (format != FIF_PNG && format != FIF_JPEG && format != FIF_BMP)
    throw HeightmapError("'" + file +
                         "' is a PNG or JPEG file without a .png, .jpg or .jpeg name; Gazebo 11 chooses its image "
                         "loader by the name and cannot read it");
  freeimage_message.clear();
  recordFileRead(file);
  // The header alone first (FIF_LOAD_NOPIXELS), where the plugin can: FreeImage decodes the pixels
  // into a buffer of the size the header declares, so a small file declaring 32769 x 32769 pixels
  // would cost 1 GB (8-bit grey) to 8 GB (64-bit colour) before any check could refuse it.
  if (FreeImage_FIFSupportsNoPixels(format))
  {
    const std::unique_ptr<FIBITMAP, BitmapDeleter> header(FreeImage_Load(format, file.c_str(), FIF_LOAD_NOPIXELS));
    if (header)
      checkHeightmapImageSize(file, FreeImage_GetWidth(header.get()), FreeImage_GetHeight(header.get()));
  }
  const std::unique_ptr<FIBITMAP, BitmapDeleter> bitmap(FreeImage_Load(format, file.c_str(), 0));
  if (!bitmap || !FreeImage_HasPixels(bitmap.get()))
    throw HeightmapError("cannot read the image '" + file + "'" +
                         (freeimage_message.empty() ? "" : ": " + freeimage_message));
  FIBITMAP* const image = bitmap.get();

  const unsigned int width = FreeImage_GetWidth(image), height = FreeImage_GetHeight(image);
  if (width != height || !isPowerOfTwo(width - 1))
    throw HeightmapError("the image '" + file + "' is " + std::to_string(width) + " x " + std::to_string(height) +
                         " pixels; Gazebo needs a square heightmap with a side of 2^n + 1 pixels (such as 129 x 129)");

  const FREE_IMAGE_TYPE type = FreeImage_GetImageType(image);
  const unsigned int bpp = FreeImage_GetBPP(image);
  const bool grey16 = type == FIT_UINT16 || type == FIT_INT16;
  const bool bytes8 = type == FIT_BITMAP && (bpp == 8 || bpp == 24 || bpp == 32);
  if (!grey16 && !bytes8)
    throw HeightmapError("the image '" + file + "' has " + pixelType(image) +
                         " pixels; heightmaps are 8-bit grey (or palette), 24/32-bit colour or 16-bit grey, "
                         "the pixel types Gazebo 11 reads heights from");

  HeightmapRaster raster;
  raster.side = int(width);
  raster.values.resize(std::size_t(width) * width);
  const FREE_IMAGE_COLOR_TYPE color_type = FreeImage_GetColorType(image);
  const bool rgb = bytes8 && (color_type == FIC_RGB || color_type == FIC_RGBALPHA);
  const unsigned int bytes_per_pixel = bpp / 8;

  // Image::GetMaxColor scans FreeImage's rows from the bottom one and keeps the first pixel whose
  // R + G + B (float, each channel clamped as in gazeboColorChannel) is largest; its R() is the max.
  float max_r = 0.0f, max_g = 0.0f, max_b = 0.0f;
  for (unsigned int y = 0; y < height; ++y)
  {
    const BYTE* line = FreeImage_GetScanLine(image, int(y));
    // ImageHeightmap reads rows top first (Image::GetData converts top-down).
    const std::size_t row = std::size_t(height - 1 - y);
    for (unsigned int x = 0; x < width; ++x)
    {
      float r, g, b;
      if (grey16)
      {
        const unsigned int word = reinterpret_cast<const std::uint16_t*>(line)[x];
        raster.values[row * width + x] = int(word) / 65535.0;
        // 16-bit grey reaches Color as value / 65535: no clamp applies.
        r = g = b = float(word) / 65535.0f;
      }
      else
      {
        // The first byte of the pixel in memory: the grey value or palette index, or blue on a
        // BGR build of FreeImage (ImageHeightmap reads channel 0 of each pixel).
        const BYTE* pixel = line + std::size_t(x) * bytes_per_pixel;
        raster.values[row * width + x] = int(pixel[0]) / 255.0;
        if (rgb)
          gazeboColor(pixel, r, g, b);
        else
          r = g = b = gazeboColorChannel(float(pixel[0]));
      }
      if (r + g + b > max_r + max_g + max_b)
      {
        max_r = r;
        max_g = g;
        max_b = b;
      }
    }
  }
  raster.max_elevation = max_r;
  const char* format_name = format == FIF_PNG ? "PNG" : format == FIF_JPEG ? "JPEG" : "BMP";
  raster.source = std::string(format_name) + ", " + pixelType(image) + ", " + std::to_string(width) + " x " +
                  std::to_string(height);
  return raster;
}

}  // namespace detail
}  // namespace map_builder::core
