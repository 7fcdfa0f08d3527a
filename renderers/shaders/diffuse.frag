#version 330 core
// Diffuse-only stand-in for pyrender's mesh.frag, for software GL. Same inputs and
// uniforms, and the same light: ambient, directional lights, point lights falling off
// with the squared distance, Lambert's cosine, a base colour factor and vertex colours
// as linear multipliers, output gamma 1/2.2. Left out: the specular terms, and (when
// nothing is emissive) the sRGB decode of each texel before the output gamma re-encodes
// it: the texel is scaled by the light's gamma-encoded factor instead, since
// (t^2.2 k)^(1/2.2) = t k^(1/2.2). Transcendentals per pixel are what cost llvmpipe
// most; this shader has one vector pow instead of two plus the specular terms.

struct Material {
    vec3 emissive_factor;
#ifdef USE_METALLIC_MATERIAL
    vec4 base_color_factor;
    float metallic_factor;
    float roughness_factor;
#endif
#ifdef HAS_BASE_COLOR_TEX
    sampler2D base_color_texture;
#endif
};

struct DirectionalLight {
    vec3 color;
    float intensity;
    vec3 direction;
};

struct PointLight {
    vec3 color;
    float intensity;
    float range;
    vec3 position;
};

uniform Material material;
uniform PointLight point_lights[MAX_POINT_LIGHTS];
uniform int n_point_lights;
uniform DirectionalLight directional_lights[MAX_DIRECTIONAL_LIGHTS];
uniform int n_directional_lights;
uniform vec3 cam_pos;
uniform vec3 ambient_light;

in vec3 frag_position;
#ifdef NORMAL_LOC
in vec3 frag_normal;
#endif
#ifdef TEXCOORD_0_LOC
in vec2 uv_0;
#endif
#ifdef COLOR_0_LOC
in vec4 color_multiplier;
#endif

out vec4 frag_color;

const float PI = 3.141592653589793;
const float DIELECTRIC = 0.04;  // share of light a non-metal reflects specularly

vec3 decode_srgb(vec3 c)
{
    return mix(c / 12.92, pow((c + 0.055) / 1.055, vec3(2.4)), step(vec3(0.04045), c));
}

void main()
{
    vec3 factor = vec3(1.0);
    float alpha = 1.0;
    float metallic = 0.0;
#ifdef USE_METALLIC_MATERIAL
    factor = material.base_color_factor.rgb;
    alpha = material.base_color_factor.a;
    metallic = clamp(material.metallic_factor, 0.0, 1.0);
#endif
#ifdef NORMAL_LOC
    vec3 n = normalize(frag_normal);
#else
    vec3 n = normalize(cam_pos - frag_position);
#endif
    vec3 light = ambient_light;
    float diffuse = (1.0 - DIELECTRIC) * (1.0 - metallic) / PI;
    for (int i = 0; i < n_point_lights; i++) {
        vec3 to_light = point_lights[i].position - frag_position;
        float d2 = dot(to_light, to_light);
        float nl = clamp(dot(n, to_light) * inversesqrt(d2), 0.001, 1.0);
        light += (diffuse * nl * point_lights[i].intensity / d2) * point_lights[i].color;
    }
    for (int i = 0; i < n_directional_lights; i++) {
        float nl = clamp(-dot(n, directional_lights[i].direction), 0.001, 1.0);
        light += (diffuse * nl * directional_lights[i].intensity) * directional_lights[i].color;
    }
    factor *= light;
#ifdef COLOR_0_LOC
    factor *= color_multiplier.rgb;
    alpha *= color_multiplier.a;
#endif
    vec3 texel = vec3(1.0);
#ifdef HAS_BASE_COLOR_TEX
    vec4 t = texture(material.base_color_texture, uv_0);
    texel = t.rgb;
    alpha *= t.a;
#endif
    vec3 emissive = material.emissive_factor * material.emissive_factor;
    vec3 color;
    if (all(equal(emissive, vec3(0.0)))) {
        color = texel * pow(factor, vec3(1.0 / 2.2));
    } else {
        color = pow(decode_srgb(texel) * factor + emissive, vec3(1.0 / 2.2));
    }
    frag_color = clamp(vec4(color, alpha), 0.0, 1.0);
}
