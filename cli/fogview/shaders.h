// GLSL of fogview. Engine programmers: the environment shader shows how
// fogmap's maps are used, the point-light shader is the paper's figure 13
// with fogmap's stable, table-based airlight.
#pragma once

namespace fogview {

// A full-screen triangle; each fragment reconstructs its world-space ray.
inline const char* kFullscreenVertex = R"(#version 410 core
out vec2 ndc;
void main() {
    vec2 p = vec2((gl_VertexID == 1) ? 3.0 : -1.0, (gl_VertexID == 2) ? 3.0 : -1.0);
    ndc = p;
    gl_Position = vec4(p, 0.0, 1.0);
}
)";

// Shared: camera rays, lat-long lookup in OpenEXR's convention (+y up,
// longitude 0 = +z, pi/2 = +x, column x at longitude pi - 2 pi (x+.5)/W),
// ray-sphere and ray-plane hits, display transform.
inline const char* kCommon = R"(
const float PI = 3.14159265358979;
uniform mat4 inv_view_proj;
uniform vec3 eye;
uniform float exposure;
uniform int linear_output;   // 1: write scene-linear radiance (EXR screenshots)

vec3 camera_ray(vec2 ndc) {
    vec4 p = inv_view_proj * vec4(ndc, 1.0, 1.0);
    return normalize(p.xyz / p.w - eye);
}

vec2 latlong_uv(vec3 d) {
    float lon = atan(d.x, d.z);
    float lat = asin(clamp(d.y, -1.0, 1.0));
    return vec2((PI - lon) / (2.0 * PI), (0.5 * PI - lat) / PI);
}

// Smallest positive t of a ray hitting a sphere, or -1.
float hit_sphere(vec3 o, vec3 d, vec4 sphere) {
    vec3 oc = o - sphere.xyz;
    float b = dot(oc, d), c = dot(oc, oc) - sphere.w * sphere.w;
    float disc = b * b - c;
    if (disc < 0.0) return -1.0;
    float s = sqrt(disc);
    float t = -b - s;
    if (t > 1e-4) return t;
    t = -b + s;
    return t > 1e-4 ? t : -1.0;
}

// Exposure, then the display transform: OpenColorIO's OCIODisplay (see
// display_transform.cpp) for the config's display and view.
vec3 display(vec3 c) {
    if (linear_output == 1) return c;
    c = max(c * exposure, 0.0);
    return clamp(OCIODisplay(vec4(c, 1.0)).rgb, 0.0, 1.0);
}
)";

// The airlight between the viewer and an object at optical depth Tvp from
// the run-time basis (docs/design.md section 11), shared by the environment
// and scene shaders.
inline const char* kAirlightInFront = R"(
uniform sampler2DArray air_maps;     // the run-time background maps: layer 1 + k is B_k
uniform sampler2D air_coefficients;  // c_k(T, column j) at texel (j, k), this frame's Tsv
uniform int air_rank;                // 0: no airlight in front of objects
uniform float beta, T;               // Tvp = beta t
uniform int depth_columns;
uniform float depth_eps, depth_scale, depth_max;

// La_env(T, Tvp) in view direction uv: the table's column of d = Tvp / T
// (s = depth_scale d - ln(1 - d), linear across columns), as runtime.json says.
vec3 airlight_in_front(vec2 uv, float tvp) {
    float d = min(tvp / T, 1.0 - depth_eps);
    float s = depth_scale * d - log(1.0 - d);
    float x = clamp(s / depth_max, 0.0, 1.0) * float(depth_columns - 1);
    int x0 = min(int(x), depth_columns - 2);
    float f = x - float(x0);
    vec3 sum = vec3(0.0);
    for (int k = 0; k < air_rank; ++k) {
        float c = mix(texelFetch(air_coefficients, ivec2(x0, k), 0).r, texelFetch(air_coefficients, ivec2(x0 + 1, k), 0).r, f);
        sum += c * texture(air_maps, vec3(uv, float(1 + k))).rgb;
    }
    return max(min(tvp, T) * exp(-T) * sum, 0.0);  // a radiance: the fit's last 1e-3 may dip below 0 where it is ~0
}

)";

// Environment mode (paper section 6.4, figure 16): background and a row of
// spheres lit by the fogged lighting, each filter's maps a texture array
// combined with per-draw weights (renderer.cpp lighting_weights):
//   X(T) = sum_i weights[i] X[layer i]
// the run-time basis e^-T X[L] + T e^-T sum_k c_k(T, inf) X[B_k], the
// paper's rank-1 basis (eq. 22), the exact map, or clear day X[L]. An object
// at optical depth Tvp = beta t is seen as e^-Tvp L_surface + La_env(T, Tvp),
// La_env = min(Tvp, T) e^-T sum_k c_k(T, Tvp) X_background[B_k] (runtime.json).
inline const char* kEnvironmentFragment = R"(
in vec2 ndc;
out vec4 color;
uniform sampler2DArray bg_maps, irr_maps, spec_maps0, spec_maps1, spec_maps2, spec_maps3;
uniform int layers;
uniform float weights[49];
uniform int model;                   // 0 clear day, 1 OpenGL exponential fog, 2 this model, 3 fog lighting only
uniform vec3 fog_color;              // OpenGL fog: mean radiance of the fogged environment
uniform float glfog_beta;            // OpenGL fog: T per scene unit for the spheres
uniform vec4 spheres[5];
uniform int sphere_count;

vec3 lighting(sampler2DArray maps, vec2 uv) {
    vec3 sum = vec3(0.0);
    for (int i = 0; i < layers; ++i) sum += weights[i] * texture(maps, vec3(uv, float(i))).rgb;
    return sum;
}

vec3 specular(int i, vec2 uv) {
    // Sampler arrays need constant indices in GLSL 4.1: one sampler per lobe.
    if (i == 0) return lighting(spec_maps0, uv);
    if (i == 1) return lighting(spec_maps1, uv);
    if (i == 2) return lighting(spec_maps2, uv);
    return lighting(spec_maps3, uv);
}

void main() {
    vec3 d = camera_ray(ndc);
    float best = 1e30;
    int hit = -1;
    for (int i = 0; i < sphere_count; ++i) {
        float t = hit_sphere(eye, d, spheres[i]);
        if (t > 0.0 && t < best) { best = t; hit = i; }
    }
    vec3 c;
    float fog_factor;
    if (hit < 0) {
        c = lighting(bg_maps, latlong_uv(d));
        fog_factor = exp(-T);
    } else {
        vec3 p = eye + best * d, n = normalize(p - spheres[hit].xyz);
        if (hit == 0) {
            c = lighting(irr_maps, latlong_uv(n)) / PI;  // white Lambertian: E / pi
        } else {
            c = specular(hit - 1, latlong_uv(reflect(d, n)));  // normalised Phong, ks = 1
        }
        fog_factor = exp(-glfog_beta * best);
        if (air_rank > 0) {
            float tvp = beta * best;
            c = exp(-tvp) * c + airlight_in_front(latlong_uv(d), tvp);
        }
    }
    if (model == 1) c = mix(fog_color, c, fog_factor);  // glFog: f c + (1 - f) fog colour
    color = vec4(display(c), 1.0);
}
)";

// Engine mode (docs/design.md section 17): fogmap's engine files shaded as
// a real-time engine shades with them. The split sum (Karis 2013):
//   specular = prefiltered(r, lod(roughness)) (F0 A + B),  (A, B) = dfg(n.v, roughness),
// prefiltered = the GGX chain (ibl.ktx2) at the level of the roughness,
// lod = (N - 1) r (2 - r) (Filament's mapping) or (N - 1) r (linear);
// diffuse = albedo E/pi, from the irradiance cube or Filament's SH9.
// Spheres: 0 white Lambertian (irradiance cube), 1 the same from SH9, 2 a
// metal (F0 = 1), 3 the chain alone (the GGX lobe, no DFG), 4 a dielectric
// (F0 = 0.04 over albedo 0.5). With ibl_runtime the chain and SH9 follow
// Tsv away from ibl.ktx2's (there the irradiance cube, made at one Tsv,
// gives way to the SH9).
// engine_maps.cpp is the CPU twin.
inline const char* kEngineFragment = R"(
in vec2 ndc;
out vec4 color;
uniform samplerCube chain, irradiance_cube;
uniform sampler2D dfg;
uniform float lod_scale;        // N - 1
uniform int linear_mapping;     // 1: lod = (N - 1) r; 0: (N - 1) r (2 - r)
uniform float roughness;
uniform int has_irradiance_cube, has_sh;
uniform vec3 sh[9];             // Filament's pre-scaled SH9 (E/pi)
uniform vec4 spheres[5];
// The chain at any Tsv (ibl_runtime): layer i of the array weighted by
// runtime_weights[i] (e^-Tsv for L, Tsv e^-Tsv c_k(Tsv) for b_k); 0 layers: ibl.ktx2.
uniform samplerCubeArray runtime_chains;
uniform int runtime_layers;
uniform float runtime_weights[16];

vec3 chain_at(vec3 r, float lod) {
    if (runtime_layers == 0) return textureLod(chain, r, lod).rgb;
    vec3 sum = vec3(0.0);
    for (int i = 0; i < runtime_layers; ++i) sum += runtime_weights[i] * textureLod(runtime_chains, vec4(r, float(i)), lod).rgb;
    return max(sum, 0.0);
}

vec3 sh_irradiance(vec3 n) {
    float basis[9] = float[9](1.0, n.y, n.z, n.x, n.y * n.x, n.y * n.z, 3.0 * n.z * n.z - 1.0, n.z * n.x, n.x * n.x - n.y * n.y);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < 9; ++i) sum += sh[i] * basis[i];
    return max(sum, 0.0);
}

vec3 irradiance_over_pi(vec3 n) {
    return has_irradiance_cube == 1 ? texture(irradiance_cube, n).rgb : sh_irradiance(n);
}

vec3 prefiltered(vec3 r, float rough) {
    float x = linear_mapping == 1 ? rough : rough * (2.0 - rough);
    return chain_at(r, lod_scale * x);
}

void main() {
    vec3 d = camera_ray(ndc);
    float best = 1e30;
    int hit = -1;
    for (int i = 0; i < 5; ++i) {
        float t = hit_sphere(eye, d, spheres[i]);
        if (t > 0.0 && t < best) { best = t; hit = i; }
    }
    vec3 c;
    if (hit < 0) {
        c = chain_at(d, 0.0);
    } else {
        vec3 p = eye + best * d, n = normalize(p - spheres[hit].xyz), v = -d;
        float nv = clamp(dot(n, v), 0.0, 1.0);
        vec3 r = reflect(d, n);
        vec2 ab = texture(dfg, vec2(nv, roughness)).rg;
        if (hit == 0) c = irradiance_over_pi(n);
        else if (hit == 1) c = has_sh == 1 ? sh_irradiance(n) : irradiance_over_pi(n);
        else if (hit == 2) c = prefiltered(r, roughness) * (ab.x + ab.y);
        else if (hit == 3) c = prefiltered(r, roughness);
        else c = 0.5 * irradiance_over_pi(n) + prefiltered(r, roughness) * (0.04 * ab.x + ab.y);
    }
    color = vec4(display(c), 1.0);
}
)";

// Scene mode (paper section 6.5): a mesh with per-vertex PRT exit radiance
// (transfer . fogged SH, made on the CPU), in front of the background.
inline const char* kMeshVertex = R"(#version 410 core
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 radiance;
uniform mat4 view_proj;
out vec3 world;
out vec3 exit_radiance;
void main() {
    world = position;
    exit_radiance = radiance;
    gl_Position = view_proj * vec4(position, 1.0);
}
)";

// Fog lighting only, or also the airlight in front (e^-Tvp L + La_env).
inline const char* kMeshFragment = R"(
in vec3 world;
in vec3 exit_radiance;
out vec4 color;
void main() {
    vec3 c = exit_radiance;
    if (air_rank > 0) {
        vec3 d = world - eye;
        float t = length(d);
        float tvp = beta * t;
        c = exp(-tvp) * c + airlight_in_front(latlong_uv(d / t), tvp);
    }
    color = vec4(display(c), 1.0);
}
)";

// Point-light mode (paper section 5, eq. 19, figure 13): spheres on a
// plane, isotropic point lights with glows, surfaces by eq. 17-18.
inline const char* kPointFragment = R"(
in vec2 ndc;
out vec4 color;
uniform sampler2D air_table;         // R(x, y), see AirlightTable in src/core/airlight.h
uniform vec2 air_size;               // (ny, nx): texture width, height
uniform sampler2D g0_table, gn_table;  // e^T G(T, theta), see SurfaceTables
uniform vec2 g_size;                 // (ntheta, nt)
uniform float g_tmax;
uniform int light_count;
uniform vec3 light_pos[8];
uniform vec3 light_rgb[8];
uniform float beta, kd, ks, phong_n;
uniform vec4 spheres[3];
// The Henyey-Greenstein glows (src/core/hg_glow.h): the HG airlight over the
// isotropic one at (Tsv, gamma), for phase g = hg_g (0: isotropic, no lookup).
uniform float hg_g;
uniform sampler2D hg_table;
uniform vec2 hg_size;                // (ny, nx): texture width, height
uniform vec2 hg_tsv;                 // (kTsvScale, kMaxTsv)
// The tabulated material of the spheres (fogmap brdf, paper section 6.3):
// layer i * N + j is slice j (theta_o = (j + .5) / N * 90 deg) of the
// original S (i = 0) or of S_eff / (Tsp e^-Tsp) at brdf_tsp[i - 1].
uniform int tabulated;               // 1: the spheres use it
uniform sampler2DArray brdf_layers;
uniform int brdf_theta_o_count, brdf_tsp_count;
uniform float brdf_tsp[16];

// Texel centres of a node-aligned table: coordinate s in [0, 1] -> (s (n-1) + .5) / n.
vec2 node_uv(vec2 s, vec2 n) { return (clamp(s, 0.0, 1.0) * (n - 1.0) + 0.5) / n; }

// Airlight for Tvp = inf at unit I0 (eq. 12 in fogmap's stable form):
// beta e^-T R delta / (4 pi D sin g (1 + rho)), rho = T tan(g/2) delta.
float airlight_inf(vec3 from, vec3 d, vec3 light) {
    vec3 to = light - from;
    float dist = length(to);
    to /= dist;
    float s = length(cross(d, to)), c = dot(d, to);
    float g = max(atan(s, c), 1e-6), delta = atan(s, -c);
    float T = beta * dist;
    float half_delta = 0.5 * delta;
    float cot_delta = half_delta < 1e-4 ? 2.0 : 2.0 * half_delta * cos(half_delta) / sin(half_delta);
    float rho = T * cot_delta;
    float r = texture(air_table, node_uv(vec2(g / PI, sqrt(rho / (1.0 + rho))), air_size)).r;
    float hg = 1.0;
    if (hg_g != 0.0) hg = texture(hg_table, node_uv(vec2(sqrt(g / PI), log(1.0 + T / hg_tsv.x) / log(1.0 + hg_tsv.y / hg_tsv.x)), hg_size)).r;
    return beta * exp(-T) * r * hg * delta / (4.0 * PI * dist * max(s, 1e-6) * (1.0 + rho));
}

// The phase over its isotropic value 1 / (4 pi), at cos theta.
float phase_ratio(float c) { return hg_g == 0.0 ? 1.0 : (1.0 - hg_g * hg_g) / pow(1.0 + hg_g * hg_g - 2.0 * hg_g * c, 1.5); }

// Eq. 5 along a segment short against its distance to the light (the
// difference form would cancel there): 8-point Gauss-Legendre per panel,
// a panel per half e-folding of the exponent, as AirlightTable does.
const float GL_X[8] = float[8](-0.9602898565, -0.7966664774, -0.5255324099, -0.1834346425, 0.1834346425, 0.5255324099, 0.7966664774, 0.9602898565);
const float GL_W[8] = float[8](0.1012285363, 0.2223810345, 0.3137066459, 0.3626837834, 0.3626837834, 0.3137066459, 0.2223810345, 0.1012285363);
int short_panels(vec3 from, vec3 d, float len, vec3 light) {
    float along = dot(light - from, d);
    float closest = length(from + clamp(along, 0.0, len) * d - light);
    if (len > 0.5 * closest) return 0;
    float rise = beta * (len + length(from + len * d - light) - length(light - from));
    return rise <= 64.0 ? max(1, int(ceil(2.0 * rise))) : 0;
}
float airlight_segment(vec3 from, vec3 d, float len, vec3 light, int panels) {
    float h = len / float(panels), dist0 = length(light - from), sum = 0.0;
    for (int p = 0; p < panels; ++p)
        for (int i = 0; i < 8; ++i) {
            float x = h * (float(p) + 0.5 * (1.0 + GL_X[i]));
            vec3 to = light - (from + x * d);
            float d2 = dot(to, to);
            // exp(-beta (x + d - D)) relative to exp(-beta D), for float range;
            // the light turns from its way towards the eye by theta, cos theta = d . to / |to|.
            sum += GL_W[i] * exp(-beta * (x + sqrt(d2) - dist0)) / d2 * phase_ratio(dot(d, to) / sqrt(d2));
        }
    return beta * exp(-beta * dist0) * 0.5 * h * sum / (4.0 * PI);
}

float g_lookup(sampler2D table, float T, float theta) {
    return exp(-T) * texture(table, node_uv(vec2(theta / PI, sqrt(T / g_tmax)), g_size)).r;
}

float angle(vec3 a, vec3 b) { return atan(length(cross(a, b)), dot(a, b)); }

vec3 brdf_slice(int group, int j0, float fj, vec2 uv) {
    int base = group * brdf_theta_o_count;
    return mix(texture(brdf_layers, vec3(uv, float(base + j0))).rgb, texture(brdf_layers, vec3(uv, float(base + j0 + 1))).rgb, fj);
}

// I0 / Dsp^2 (e^-Tsp S(w_s) + S_eff(w_s; Tsp)) per unit I0 / Dsp^2: the
// directly transmitted light through the original BRDF, the airlight through
// the effective one (eq. 24). theta_o linear between slices, ln Tsp linear
// between the effective BRDFs' nodes (held beyond them).
vec3 tabulated_radiance(vec3 n, vec3 v, vec3 s, float tsp) {
    float cos_o = clamp(dot(n, v), 0.0, 1.0);
    vec3 t = v - cos_o * n;
    t = length(t) > 1e-5 ? normalize(t) : normalize(abs(n.x) < 0.9 ? cross(n, vec3(1, 0, 0)) : cross(n, vec3(0, 1, 0)));
    vec3 b = cross(n, t);
    vec3 local = vec3(dot(s, t), dot(s, b), dot(s, n));
    vec2 uv = latlong_uv(vec3(local.y, local.z, local.x));  // the slice map: +Y the normal, +Z the outgoing azimuth
    float jf = clamp(acos(cos_o) / (0.5 * PI) * float(brdf_theta_o_count) - 0.5, 0.0, float(brdf_theta_o_count - 1));
    int j0 = min(int(jf), brdf_theta_o_count - 2);
    float fj = jf - float(j0);
    int i0 = 0;
    float ft = 0.0;
    float lt = log(max(tsp, 1e-30));
    if (brdf_tsp_count > 1 && lt > log(brdf_tsp[0])) {
        i0 = brdf_tsp_count - 2;
        for (int i = 0; i + 1 < brdf_tsp_count; ++i)
            if (lt <= log(brdf_tsp[i + 1])) { i0 = i; break; }
        ft = clamp((lt - log(brdf_tsp[i0])) / (log(brdf_tsp[i0 + 1]) - log(brdf_tsp[i0])), 0.0, 1.0);
    }
    int i1 = min(i0 + 1, brdf_tsp_count - 1);
    vec3 eff = tsp * exp(-tsp) * mix(brdf_slice(1 + i0, j0, fj, uv), brdf_slice(1 + i1, j0, fj, uv), ft);
    return exp(-tsp) * brdf_slice(0, j0, fj, uv) + eff;
}

void main() {
    vec3 d = camera_ray(ndc);
    float best = 1e30;
    vec3 n = vec3(0.0);
    bool on_sphere = false;
    if (d.y < 0.0) { best = -eye.y / d.y; n = vec3(0.0, 1.0, 0.0); }   // the plane y = 0
    for (int i = 0; i < 3; ++i) {
        float t = hit_sphere(eye, d, spheres[i]);
        if (t > 0.0 && t < best) { best = t; n = normalize(eye + t * d - spheres[i].xyz); on_sphere = true; }
    }
    bool surface = best < 1e29;
    vec3 p = eye + best * d;
    vec3 glow = vec3(0.0), lp = vec3(0.0);
    for (int i = 0; i < light_count; ++i) {
        // Airlight along the ray (eq. 11): all of it, less what lies beyond the
        // surface, La(Tvp) = La_inf(V) - e^-Tvp La_inf(P); short segments directly.
        int panels = surface ? short_panels(eye, d, best, light_pos[i]) : 0;
        float la;
        if (panels > 0) la = airlight_segment(eye, d, best, light_pos[i], panels);
        else {
            la = airlight_inf(eye, d, light_pos[i]);
            if (surface) la = max(0.0, la - exp(-beta * best) * airlight_inf(p, d, light_pos[i]));
        }
        glow += la * light_rgb[i];
        if (surface) {
            vec3 to = light_pos[i] - p;
            float dsp = length(to);
            to /= dsp;
            float tsp = beta * dsp, direct = exp(-tsp) / (dsp * dsp);
            if (on_sphere && tabulated == 1) {
                lp += tabulated_radiance(n, -d, to, tsp) / (dsp * dsp) * light_rgb[i];
                continue;
            }
            float theta_s = angle(n, to), theta_r = angle(reflect(d, n), to);
            float air = beta / (2.0 * PI * dsp);                          // b^2 / (2 pi Tsp)
            float diffuse = kd * (direct * max(cos(theta_s), 0.0) + air * g_lookup(g0_table, tsp, theta_s));  // eq. 17
            float spec = ks * (direct * pow(max(cos(theta_r), 0.0), phong_n) + air * g_lookup(gn_table, tsp, theta_r));  // eq. 18
            lp += (diffuse + spec) * light_rgb[i];
        }
    }
    vec3 c = glow + (surface ? exp(-beta * best) * lp : vec3(0.0));  // eq. 19
    color = vec4(display(c), 1.0);
}
)";

}  // namespace fogview
