"""The gl renderer's shaders (GLSL 3.30): sources in, nothing computed here.

Programs: surfaces (`surface_fragment`: filled polygons lit per pixel in
linear light, shadowed, with ambient occlusion when given, written as sRGB;
made for each combination of lights, as straight-line code), `LINE` (lines
and wireframe edges as screen-space quads with anti-aliased edges), `DEPTH`
(the shadow map's and the occlusion pre-pass's depth only), the ground
(`ground_fragment`: the plane that only catches shadows) and `OCCLUSION`
(screen-space ambient occlusion from the pre-pass's depth), `FXAA` (anti-aliasing) and `RESET`
(the kept picture's damaged tiles cleared for drawing again). `encode` is the sRGB transfer function of
IEC 61966-2-1, the same curve as `charli.colour.linear_to_srgb` (a test
compares the two).
"""

MAX_LIGHTS = 16
MAX_TAPS = 16
MAX_KERNEL = 32

INSTANCE = """
uniform mat4 u_vp;
in vec4 i_m0;
in vec4 i_m1;
in vec4 i_m2;
in vec4 i_m3;
in vec4 i_colour;
in float i_shine;
"""

ENCODE = """
vec3 encode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}
"""

def shadow_source(taps: int) -> str:
    """`visibility(p, n)`: the fraction of the shadowed light reaching p (normal n), percentage-closer
    filtered over `taps` taps, each a bilinear 2x2 comparison (0 taps: always 1)."""
    head = """
uniform sampler2DShadow u_shadow_map;
uniform mat4 u_shadow_vp;
uniform vec2 u_taps[%d];
uniform float u_bias;              // along the light, in the map's depth units
uniform float u_offset;            // along the normal, in world units (about a texel)
""" % max(taps, 1)
    if taps <= 0:
        return head + "float visibility(vec3 p, vec3 n) { return 1.0; }\n"
    return head + """
float visibility(vec3 p, vec3 n) {
    vec4 s = u_shadow_vp * vec4(p + n * u_offset, 1.0);
    vec3 q = s.xyz / s.w * 0.5 + 0.5;
    float inside = step(0.0, q.x) * step(q.x, 1.0) * step(0.0, q.y) * step(q.y, 1.0) * step(q.z, 1.0);
    float sum = 0.0;
    for (int i = 0; i < %d; ++i)
        sum += texture(u_shadow_map, vec3(q.xy + u_taps[i], q.z - u_bias));
    return mix(1.0, sum / %d.0, inside);
}
""" % (taps, taps)


def lights_source(kinds: tuple[str, ...], shadowed: int, specular: bool) -> str:
    """`shade(p, n, base, shine, ao)`: Blinn-Phong in linear light at p with normal n (facing the
    viewer) under the lights of `kinds` ("point" or "dir", in the order of the uniforms), the one
    at `shadowed` (-1: none) shadowed; a highlight where `specular` and shine >= 0. Straight-line code, a program per combination: llvmpipe runs both sides of a
    branch and every turn of a loop over uniforms, so loops over lights cost as much as the
    longest case. The occlusion dims the ambient light and the lights that cast no shadow."""
    lines = ["""
#define MAX_LIGHTS %d
uniform vec3 u_eye;
uniform vec4 u_lpos[MAX_LIGHTS];   // a point light's position, or the way towards a distant light
uniform vec3 u_lcol[MAX_LIGHTS];
uniform vec3 u_ambient;            // even ambient light
uniform vec3 u_sky;                // hemisphere ambient from above ...
uniform vec3 u_below;              // ... and from below
uniform float u_specular;
vec3 shade(vec3 p, vec3 n, vec3 base, float shine, float ao) {
    vec3 c = (u_ambient + mix(u_below, u_sky, 0.5 + 0.5 * n.y)) * base * ao;
    vec3 V = normalize(u_eye - p);
    vec3 L;
    float ndl;
    vec3 lit;""" % MAX_LIGHTS]
    for i, kind in enumerate(kinds[:MAX_LIGHTS]):
        towards = f"normalize(u_lpos[{i}].xyz - p)" if kind == "point" else f"u_lpos[{i}].xyz"
        lines.append(f"    L = {towards};")
        lines.append("    ndl = max(dot(n, L), 0.0);")
        lines.append("    lit = base * ndl;")
        if specular:
            lines.append("    if (shine >= 0.0) lit += u_specular * pow(max(dot(n, normalize(L + V)), 0.0), "
                         "max(shine, 0.0001)) * step(0.0, ndl - 1e-6);")
        vis = " * visibility(p, n)" if i == shadowed else " * ao"
        lines.append(f"    c += u_lcol[{i}] * lit{vis};")
    lines.append("    return c;\n}\n")
    return "\n".join(lines)


SURFACE_VERTEX = "#version 330\n" + INSTANCE + """
in vec3 in_pos;
out vec3 v_world;
flat out vec4 v_colour;
flat out float v_shine;
void main() {
    vec4 w = mat4(i_m0, i_m1, i_m2, i_m3) * vec4(in_pos, 1.0);
    v_world = w.xyz;
    v_colour = i_colour;
    v_shine = i_shine;
    gl_Position = u_vp * w;
}
"""

# flat normals from the derivatives of the world position: each polygon's own plane, whatever
# the instance's transform (mirrors and non-uniform scales included), turned to the viewer
def surface_fragment(kinds: tuple[str, ...], shadowed: int, specular: bool, taps: int, occlusion: bool) -> str:
    """The surfaces' fragment shader for one combination of lights, shadow and occlusion."""
    ao = "texture(u_ao, gl_FragCoord.xy / u_viewport).r" if occlusion else "1.0"
    return ("#version 330\n" + shadow_source(taps if shadowed >= 0 else 0) + lights_source(kinds, shadowed, specular)
            + ENCODE + """
uniform sampler2D u_ao;
uniform vec2 u_viewport;
in vec3 v_world;
flat in vec4 v_colour;
flat in float v_shine;
out vec4 f_colour;
void main() {
    vec3 n = cross(dFdx(v_world), dFdy(v_world));
    float len = length(n);
    n = len > 0.0 ? n / len : vec3(0.0, 1.0, 0.0);
    n *= sign(dot(n, u_eye - v_world) + 1e-30);
    f_colour = vec4(encode(shade(v_world, n, v_colour.rgb, v_shine, %s)), v_colour.a);
}
""" % ao)


# a segment as a quad: both ends projected, pushed apart across the segment by half the width
# plus a pixel of fringe, and out along it by half the width (square caps join polylines)
LINE_VERTEX = "#version 330\n" + INSTANCE + """
uniform vec2 u_viewport;
uniform float u_scale;             // pixels per linewidth unit (the picture's smaller side / 720)
in vec3 in_a;
in vec3 in_b;
in vec2 in_corner;                 // x: 0 at a, 1 at b; y: -1 or +1 across
flat out vec4 v_colour;
out float v_across;                // pixels from the centre line
flat out float v_half;             // half the drawn width, in pixels
flat out float v_cover;            // the coverage of a line thinner than a pixel
void main() {
    mat4 m = mat4(i_m0, i_m1, i_m2, i_m3);
    vec4 pa = u_vp * (m * vec4(in_a, 1.0));
    vec4 pb = u_vp * (m * vec4(in_b, 1.0));
    float eps = 1e-5;
    if (pa.w < eps) pa = mix(pa, pb, (eps - pa.w) / (pb.w - pa.w));   // clipped at the eye
    if (pb.w < eps) pb = mix(pb, pa, (eps - pb.w) / (pa.w - pb.w));
    vec2 half_view = 0.5 * u_viewport;
    vec2 sa = pa.xy / pa.w * half_view, sb = pb.xy / pb.w * half_view;
    vec2 d = sb - sa;
    float len = length(d);
    vec2 t = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    vec2 across = vec2(-t.y, t.x);
    float width = max(i_shine, 0.0) * u_scale;
    float drawn = max(width, 1.0);
    v_half = 0.5 * drawn;
    v_cover = width < 1.0 ? width : 1.0;
    float reach = v_half + 1.0;
    bool at_b = in_corner.x > 0.5;
    vec4 p = at_b ? pb : pa;
    vec2 s = (at_b ? sb : sa) + across * in_corner.y * reach + t * (at_b ? 1.0 : -1.0) * v_half;
    v_across = in_corner.y * reach;
    v_colour = i_colour;
    gl_Position = vec4(s / half_view * p.w, p.z, p.w);
}
"""

LINE_FRAGMENT = "#version 330\n" + ENCODE + """
flat in vec4 v_colour;
in float v_across;
flat in float v_half;
flat in float v_cover;
out vec4 f_colour;
void main() {
    float a = clamp(v_half + 0.5 - abs(v_across), 0.0, 1.0) * v_cover * v_colour.a;
    if (a <= 0.0) discard;
    f_colour = vec4(encode(v_colour.rgb), a);
}
"""

DEPTH_VERTEX = "#version 330\n" + INSTANCE + """
in vec3 in_pos;
void main() {
    gl_Position = u_vp * (mat4(i_m0, i_m1, i_m2, i_m3) * vec4(in_pos, 1.0));
}
"""

DEPTH_FRAGMENT = """
#version 330
void main() {
}
"""

# the ground: a square under the scene, invisible but for the shadows on it (and the occlusion)
GROUND_VERTEX = """
#version 330
uniform mat4 u_vp;
uniform vec3 u_centre;
uniform float u_half;
in vec2 in_pos;
out vec3 v_world;
out vec2 v_at;
void main() {
    v_at = in_pos;
    v_world = u_centre + vec3(in_pos.x * u_half, 0.0, in_pos.y * u_half);
    gl_Position = u_vp * vec4(v_world, 1.0);
}
"""

def ground_fragment(taps: int, occlusion: bool) -> str:
    """The ground's fragment shader: the background's colour, darkened by the shadow (`taps` > 0) and
    the occlusion, fading out towards its edge."""
    ao = "texture(u_ao, gl_FragCoord.xy / u_viewport).r" if occlusion else "1.0"
    return ("#version 330\n" + shadow_source(taps) + ENCODE + """
uniform vec3 u_background;         // linear
uniform float u_darkness;
uniform sampler2D u_ao;
uniform vec2 u_viewport;
in vec3 v_world;
in vec2 v_at;
out vec4 f_colour;
void main() {
    float fade = 1.0 - smoothstep(0.55, 1.0, length(v_at));
    float shadow = 1.0 - visibility(v_world, vec3(0.0, 1.0, 0.0));
    float keep = (1.0 - u_darkness * shadow * fade) * mix(1.0, %s, fade);
    f_colour = vec4(encode(u_background * keep), 1.0);
}
""" % ao)


SCREEN_VERTEX = """
#version 330
in vec2 in_pos;
void main() {
    gl_Position = vec4(in_pos, 0.0, 1.0);
}
"""

# ambient occlusion from the depth of the pre-pass: the points around each pixel (a fixed spiral
# of offsets within `u_radius`, in world units) that rise above its tangent plane occlude it
OCCLUSION_FRAGMENT = """
#version 330
#define MAX_KERNEL %d
uniform sampler2D u_depth;
uniform mat4 u_unproject;          // clip to camera coordinates (the picture's flip included)
uniform vec2 u_viewport;
uniform float u_radius;
uniform float u_focal;             // pixels per unit at unit distance
uniform float u_strength;
uniform vec2 u_kernel[MAX_KERNEL];
uniform int u_nkernel;
out float f_ao;
vec3 at(vec2 uv) {
    vec4 p = u_unproject * vec4(uv * 2.0 - 1.0, texture(u_depth, uv).r * 2.0 - 1.0, 1.0);
    return p.xyz / p.w;
}
void main() {
    vec2 uv = gl_FragCoord.xy / u_viewport;
    if (texture(u_depth, uv).r >= 1.0) { f_ao = 1.0; return; }
    vec3 p = at(uv);
    vec3 n = normalize(cross(dFdx(p), dFdy(p)));
    if (dot(n, p) > 0.0) n = -n;
    float reach = u_radius * u_focal / max(-p.z, 1e-6);
    float occluded = 0.0;
    for (int i = 0; i < u_nkernel; ++i) {
        vec3 v = at(uv + u_kernel[i] * reach / u_viewport) - p;
        float d = length(v);
        if (d > 1e-6)
            occluded += max(dot(n, v) / d - 0.15, 0.0) * (1.0 - smoothstep(0.5 * u_radius, 2.0 * u_radius, d));
    }
    f_ao = clamp(1.0 - u_strength * occluded / float(u_nkernel), 0.0, 1.0);
}
""" % MAX_KERNEL

# fast approximate anti-aliasing (after Lottes's FXAA, its first PC version): along an edge found
# from the luma of the four diagonal neighbours, the picture is blurred a little; where the blur
# would overshoot the neighbourhood's range, a shorter one is kept
FXAA_FRAGMENT = """
#version 330
uniform sampler2D u_image;
uniform vec2 u_texel;
out vec4 f_colour;
float luma(vec3 c) { return dot(c, vec3(0.299, 0.587, 0.114)); }
void main() {
    ivec2 at = ivec2(gl_FragCoord.xy);
    ivec2 top = textureSize(u_image, 0) - 1;
    // the four diagonal neighbours and the pixel itself, read unfiltered
    vec3 nw = texelFetch(u_image, clamp(at + ivec2(-1, -1), ivec2(0), top), 0).rgb;
    vec3 ne = texelFetch(u_image, clamp(at + ivec2(1, -1), ivec2(0), top), 0).rgb;
    vec3 sw = texelFetch(u_image, clamp(at + ivec2(-1, 1), ivec2(0), top), 0).rgb;
    vec3 se = texelFetch(u_image, clamp(at + ivec2(1, 1), ivec2(0), top), 0).rgb;
    vec3 m = texelFetch(u_image, at, 0).rgb;
    float lnw = luma(nw), lne = luma(ne), lsw = luma(sw), lse = luma(se), lm = luma(m);
    float lo = min(lm, min(min(lnw, lne), min(lsw, lse)));
    float hi = max(lm, max(max(lnw, lne), max(lsw, lse)));
    vec2 uv = gl_FragCoord.xy * u_texel;
    vec2 dir = vec2(-((lnw + lne) - (lsw + lse)), (lnw + lsw) - (lne + lse));
    float reduce = max((lnw + lne + lsw + lse) * (0.25 / 8.0), 1.0 / 128.0);
    float scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
    dir = clamp(dir * scale, vec2(-8.0), vec2(8.0)) * u_texel;
    vec3 a = 0.5 * (texture(u_image, uv + dir * (1.0 / 3.0 - 0.5)).rgb
                    + texture(u_image, uv + dir * (2.0 / 3.0 - 0.5)).rgb);
    vec3 b = a * 0.5 + 0.25 * (texture(u_image, uv - dir * 0.5).rgb + texture(u_image, uv + dir * 0.5).rgb);
    float lb = luma(b);
    f_colour = vec4((lb < lo || lb > hi) ? a : b, 1.0);
}
"""


# the kept picture's damaged tiles made ready for drawing again: the background's colour (read from
# a texel cleared to it, so that the bytes are the clear's) and the far depth, whatever was there
RESET_VERTEX = """
#version 330
in vec2 in_pos;
void main() {
    gl_Position = vec4(in_pos, 1.0, 1.0);
}
"""

RESET_FRAGMENT = """
#version 330
uniform sampler2D u_background;
out vec4 f_colour;
void main() {
    f_colour = texelFetch(u_background, ivec2(0), 0);
}
"""
