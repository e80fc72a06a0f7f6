// Panorama projections and camera models: the GPU twin of render/src/geometry.cpp. Keep the
// two operation for operation identical (the CPU reference is tested against this).
const float kPi = 3.14159265358979;
const float kMinForward = 1e-6;

// kProjection: 0 equirect, 1 cylindrical (latitude = atan(y), |latitude| <= lat_max).
vec3 panoramaDirection(vec2 pixel, vec2 panoSize, float tanLatMax) {
  float a = (0.5 - (pixel.x + 0.5) / panoSize.x) * (2.0 * kPi);
  float s = 0.5 - (pixel.y + 0.5) / panoSize.y;
  float e = kProjection == 0u ? s * kPi : atan(s * (2.0 * tanLatMax));
  float ce = cos(e);
  return vec3(ce * cos(a), ce * sin(a), sin(e));
}

// kCamera: 0 pinhole (camera = fx, fy, cx, cy in pixels), 1 equiangular (fx, fy in pixels per
// radian). Returns false behind the camera.
bool projectToCamera(vec3 d, vec4 camera, out vec2 uv) {
  if (!(d.x > kMinForward)) return false;
  if (kCamera == 0u) {
    float inv = 1.0 / d.x;
    uv = vec2(camera.z - camera.x * (d.y * inv), camera.w - camera.y * (d.z * inv));
  } else {
    float az = atan(d.y, d.x);
    float el = asin(clamp(d.z, -1.0, 1.0));
    uv = vec2(camera.z - camera.x * az, camera.w - camera.y * el);
  }
  return true;
}

vec3 cameraRay(vec2 uv, vec4 camera) {
  if (kCamera == 0u)
    return normalize(vec3(1.0, (camera.z - uv.x) / camera.x, (camera.w - uv.y) / camera.y));
  float az = (camera.z - uv.x) / camera.x;
  float el = (camera.w - uv.y) / camera.y;
  float ce = cos(el);
  return vec3(ce * cos(az), ce * sin(az), sin(el));
}

bool insideFrame(vec2 uv, vec2 frameSize) {
  return uv.x >= -0.5 && uv.x <= frameSize.x - 0.5 && uv.y >= -0.5 && uv.y <= frameSize.y - 0.5;
}

float featherWeight(vec2 uv, vec2 frameSize) {
  float wu = min(uv.x + 0.5, frameSize.x - 0.5 - uv.x) / (0.5 * frameSize.x);
  float wv = min(uv.y + 0.5, frameSize.y - 0.5 - uv.y) / (0.5 * frameSize.y);
  return max(wu, 0.0) * max(wv, 0.0);
}
