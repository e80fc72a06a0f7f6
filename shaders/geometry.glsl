// Panorama projections and camera models: the GPU twin of render/src/geometry.cpp. Keep the
// two operation for operation identical (the CPU reference is tested against this).
const float kPi = 3.14159265358979;
const float kMinForward = 1e-6;
const float kMinRadius = 1e-12;
const float kMinSlope = 1e-3;
const int kUndistortIterations = 10;  // render::kUndistortIterations

// kProjection: 0 equirect, 1 cylindrical (latitude = atan(y), |latitude| <= lat_max).
vec3 panoramaDirection(vec2 pixel, vec2 panoSize, float tanLatMax) {
  float a = (0.5 - (pixel.x + 0.5) / panoSize.x) * (2.0 * kPi);
  float s = 0.5 - (pixel.y + 0.5) / panoSize.y;
  float e = kProjection == 0u ? s * kPi : atan(s * (2.0 * tanLatMax));
  float ce = cos(e);
  return vec3(ce * cos(a), ce * sin(a), sin(e));
}

// kCamera (render::CameraKind): 0 pinhole (camera = fx, fy, cx, cy in pixels), 1 equiangular
// (fx, fy in pixels per radian), 2 fisheye (Kannala-Brandt: lensK = k1, k2, k3, k4), 3 radtan
// (lensK = k1, k2, p1, p2, lensL.x = k3). lensL.y is CameraModel::limit: the fisheye's largest
// angle off the optical axis, the radtan's largest squared undistorted radius. Returns false
// where projection stops (behind the camera, beyond the limit).
bool projectToCamera(vec3 d, vec4 camera, vec4 lensK, vec2 lensL, out vec2 uv) {
  if (kCamera == 2u) {
    // theta from atan(y, x), not atan(r / d.x): valid beyond 90 deg off-axis.
    float r = sqrt(d.y * d.y + d.z * d.z);
    float theta = atan(r, d.x);
    if (!(theta <= lensL.y)) return false;
    float t2 = theta * theta;
    float s = (r > kMinRadius ? theta / r : 1.0 / d.x) *
              (1.0 + t2 * (lensK.x + t2 * (lensK.y + t2 * (lensK.z + t2 * lensK.w))));
    uv = vec2(camera.z - camera.x * (s * d.y), camera.w - camera.y * (s * d.z));
    return true;
  }
  if (!(d.x > kMinForward)) return false;
  if (kCamera == 0u) {
    float inv = 1.0 / d.x;
    uv = vec2(camera.z - camera.x * (d.y * inv), camera.w - camera.y * (d.z * inv));
  } else if (kCamera == 3u) {
    // OpenCV's normalised coordinates: x right (-y of ours), y down (-z of ours).
    float inv = 1.0 / d.x;
    float x = -(d.y * inv), y = -(d.z * inv);
    float r2 = x * x + y * y;
    if (!(r2 <= lensL.y)) return false;
    float radial = 1.0 + r2 * (lensK.x + r2 * (lensK.y + r2 * lensL.x));
    float xy = x * y;
    float xd = x * radial + 2.0 * lensK.z * xy + lensK.w * (r2 + 2.0 * x * x);
    float yd = y * radial + lensK.z * (r2 + 2.0 * y * y) + 2.0 * lensK.w * xy;
    uv = vec2(camera.z + camera.x * xd, camera.w + camera.y * yd);
  } else {
    float az = atan(d.y, d.x);
    float el = asin(clamp(d.z, -1.0, 1.0));
    uv = vec2(camera.z - camera.x * az, camera.w - camera.y * el);
  }
  return true;
}

vec3 cameraRay(vec2 uv, vec4 camera, vec4 lensK, vec2 lensL) {
  if (kCamera == 0u)
    return normalize(vec3(1.0, (camera.z - uv.x) / camera.x, (camera.w - uv.y) / camera.y));
  if (kCamera == 2u) {
    // Newton on theta_d(theta) = |(a, b)| from theta = theta_d, clamped to [0, limit].
    float a = (camera.z - uv.x) / camera.x;
    float b = (camera.w - uv.y) / camera.y;
    float rd = sqrt(a * a + b * b);
    float theta = min(rd, lensL.y);
    for (int i = 0; i < kUndistortIterations; ++i) {
      float t2 = theta * theta;
      float f =
          theta * (1.0 + t2 * (lensK.x + t2 * (lensK.y + t2 * (lensK.z + t2 * lensK.w)))) - rd;
      float df = 1.0 + t2 * (3.0 * lensK.x +
                             t2 * (5.0 * lensK.y + t2 * (7.0 * lensK.z + t2 * (9.0 * lensK.w))));
      theta = min(max(theta - f / max(df, kMinSlope), 0.0), lensL.y);
    }
    float s = rd > kMinRadius ? sin(theta) / rd : 1.0;
    return vec3(cos(theta), s * a, s * b);
  }
  if (kCamera == 3u) {
    // Newton on the 2-D distortion from the distorted point (OpenCV's normalised coordinates).
    float xd = (uv.x - camera.z) / camera.x;
    float yd = (uv.y - camera.w) / camera.y;
    float x = xd, y = yd;
    for (int i = 0; i < kUndistortIterations; ++i) {
      float r2 = x * x + y * y;
      float radial = 1.0 + r2 * (lensK.x + r2 * (lensK.y + r2 * lensL.x));
      float dradial = lensK.x + r2 * (2.0 * lensK.y + r2 * (3.0 * lensL.x));
      float xy = x * y;
      float ex = x * radial + 2.0 * lensK.z * xy + lensK.w * (r2 + 2.0 * x * x) - xd;
      float ey = y * radial + lensK.z * (r2 + 2.0 * y * y) + 2.0 * lensK.w * xy - yd;
      float jxx = radial + 2.0 * x * x * dradial + 2.0 * lensK.z * y + 6.0 * lensK.w * x;
      float jxy = 2.0 * xy * dradial + 2.0 * lensK.z * x + 2.0 * lensK.w * y;
      float jyy = radial + 2.0 * y * y * dradial + 6.0 * lensK.z * y + 2.0 * lensK.w * x;
      float det = jxx * jyy - jxy * jxy;
      x = x - (jyy * ex - jxy * ey) / det;
      y = y - (jxx * ey - jxy * ex) / det;
    }
    return normalize(vec3(1.0, -x, -y));
  }
  float az = (camera.z - uv.x) / camera.x;
  float el = (camera.w - uv.y) / camera.y;
  float ce = cos(el);
  return vec3(ce * cos(az), ce * sin(az), sin(el));
}

bool insideFrame(vec2 uv, vec2 frameSize) {
  return uv.x >= -0.5 && uv.x <= frameSize.x - 0.5 && uv.y >= -0.5 && uv.y <= frameSize.y - 0.5;
}

// 1 + a r^2 + b r^4 + c r^6 at frame pixel uv, r^2 = |uv - (cx, cy)|^2 vignetting.w
// (render::vignettingFactor).
float vignettingFactor(vec2 uv, vec4 camera, vec4 vignetting) {
  float du = uv.x - camera.z, dv = uv.y - camera.w;
  float r2 = (du * du + dv * dv) * vignetting.w;
  return 1.0 + r2 * (vignetting.x + r2 * (vignetting.y + r2 * vignetting.z));
}

// A channel at the top of the 8-bit range records only a lower bound of the scene; where the
// compensation k = 1 / (gain V) is below 1 it would make the scene too dark there, so such a
// sample counts only where no other frame sees the pixel (render::clippedSample).
const float kClipLevel = 250.0 / 255.0;
const float kClippedWeight = 1.0 / 1024.0;
bool clippedSample(vec3 c, vec3 k) {
  return (c.x >= kClipLevel && k.x < 1.0) || (c.y >= kClipLevel && k.y < 1.0) ||
         (c.z >= kClipLevel && k.z < 1.0);
}

float featherWeight(vec2 uv, vec2 frameSize) {
  float wu = min(uv.x + 0.5, frameSize.x - 0.5 - uv.x) / (0.5 * frameSize.x);
  float wv = min(uv.y + 0.5, frameSize.y - 0.5 - uv.y) / (0.5 * frameSize.y);
  return max(wu, 0.0) * max(wv, 0.0);
}
