#include "display_transform.h"

#include <OpenColorIO/OpenColorIO.h>

#include <cstdlib>

#include "core/error.h"
#include "io/image_io.h"

namespace OCIO = OCIO_NAMESPACE;

namespace fogview {

DisplayTransform::DisplayTransform(const std::string& config_path, const std::string& display_name, const std::string& view_name) {
    std::string path = config_path;
    if (path.empty()) {
        const char* env = std::getenv("OCIO");
        path = (env && *env) ? env : fogmap::bundled_ocio_config();
    }
    OCIO::ConstConfigRcPtr config;
    try {
        config = OCIO::Config::CreateFromFile(path.c_str());
    } catch (const OCIO::Exception& e) {
        throw fogmap::Error(fogmap::Error::Kind::InvalidArgument, "--ocio-config " + path + ": " + e.what());
    }
    const std::string display = display_name.empty() ? config->getDefaultDisplay() : display_name;
    bool display_known = false;
    for (int i = 0; i < config->getNumDisplays(); ++i) display_known |= display == config->getDisplay(i);
    if (!display_known) throw fogmap::Error(fogmap::Error::Kind::InvalidArgument, "--display: '" + display + "' is not a display of " + path);
    const std::string view = view_name.empty() ? config->getDefaultView(display.c_str()) : view_name;
    bool view_known = false;
    for (int i = 0; i < config->getNumViews(display.c_str()); ++i) view_known |= view == config->getView(display.c_str(), i);
    if (!view_known) throw fogmap::Error(fogmap::Error::Kind::InvalidArgument, "--view: '" + view + "' is not a view of display '" + display + "'");
    description_ = path + ": " + display + " / " + view;

    auto transform = OCIO::DisplayViewTransform::Create();
    transform->setSrc(OCIO::ROLE_SCENE_LINEAR);
    transform->setDisplay(display.c_str());
    transform->setView(view.c_str());
    auto gpu = config->getProcessor(transform)->getDefaultGPUProcessor();
    auto desc = OCIO::GpuShaderDesc::CreateShaderDesc();
    desc->setLanguage(OCIO::GPU_LANGUAGE_GLSL_4_0);
    desc->setFunctionName("OCIODisplay");
    desc->setResourcePrefix("ocio_");
    gpu->extractGpuShaderInfo(desc);
    glsl_ = desc->getShaderText();

    auto filter = [](OCIO::Interpolation i) { return i == OCIO::INTERP_NEAREST ? GL_NEAREST : GL_LINEAR; };
    for (unsigned i = 0; i < desc->getNum3DTextures(); ++i) {
        const char *texture, *sampler;
        unsigned edge;
        OCIO::Interpolation interpolation;
        desc->get3DTexture(i, texture, sampler, edge, interpolation);
        const float* values;
        desc->get3DTextureValues(i, values);
        GLuint id;
        glGenTextures(1, &id);
        glBindTexture(GL_TEXTURE_3D, id);
        glTexImage3D(GL_TEXTURE_3D, 0, GL_RGB32F, edge, edge, edge, 0, GL_RGB, GL_FLOAT, values);
        glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, filter(interpolation));
        glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, filter(interpolation));
        for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R}) glTexParameteri(GL_TEXTURE_3D, wrap, GL_CLAMP_TO_EDGE);
        textures_.push_back({sampler, GL_TEXTURE_3D, id});
    }
    for (unsigned i = 0; i < desc->getNumTextures(); ++i) {
        const char *texture, *sampler;
        unsigned width, height;
        OCIO::GpuShaderDesc::TextureType channel;
        OCIO::Interpolation interpolation;
        desc->getTexture(i, texture, sampler, width, height, channel, interpolation);
        const float* values;
        desc->getTextureValues(i, values);
        const bool red = channel == OCIO::GpuShaderDesc::TEXTURE_RED_CHANNEL;
        const GLenum target = height > 1 ? GL_TEXTURE_2D : GL_TEXTURE_1D;
        GLuint id;
        glGenTextures(1, &id);
        glBindTexture(target, id);
        if (target == GL_TEXTURE_2D)
            glTexImage2D(GL_TEXTURE_2D, 0, red ? GL_R32F : GL_RGB32F, width, height, 0, red ? GL_RED : GL_RGB, GL_FLOAT, values);
        else
            glTexImage1D(GL_TEXTURE_1D, 0, red ? GL_R32F : GL_RGB32F, width, 0, red ? GL_RED : GL_RGB, GL_FLOAT, values);
        glTexParameteri(target, GL_TEXTURE_MIN_FILTER, filter(interpolation));
        glTexParameteri(target, GL_TEXTURE_MAG_FILTER, filter(interpolation));
        glTexParameteri(target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        textures_.push_back({sampler, target, id});
    }
    // Dynamic properties (exposure, gamma...) of the processor, at their values.
    for (unsigned i = 0; i < desc->getNumUniforms(); ++i) {
        OCIO::GpuShaderDesc::UniformData data;
        const std::string name = desc->getUniform(i, data);
        uniforms_.push_back([name, data](GLuint program) {
            const GLint at = glGetUniformLocation(program, name.c_str());
            switch (data.m_type) {
                case OCIO::UNIFORM_DOUBLE: glUniform1f(at, static_cast<float>(data.m_getDouble())); break;
                case OCIO::UNIFORM_BOOL: glUniform1i(at, data.m_getBool() ? 1 : 0); break;
                case OCIO::UNIFORM_FLOAT3: glUniform3fv(at, 1, data.m_getFloat3().data()); break;
                case OCIO::UNIFORM_VECTOR_FLOAT: glUniform1fv(at, static_cast<GLsizei>(data.m_vectorFloat.m_getSize()), data.m_vectorFloat.m_getVector()); break;
                case OCIO::UNIFORM_VECTOR_INT: glUniform1iv(at, static_cast<GLsizei>(data.m_vectorInt.m_getSize()), data.m_vectorInt.m_getVector()); break;
                default: break;
            }
        });
    }
}

void DisplayTransform::bind(GLuint program, int first_unit) const {
    for (size_t i = 0; i < textures_.size(); ++i) {
        glActiveTexture(GL_TEXTURE0 + first_unit + static_cast<int>(i));
        glBindTexture(textures_[i].target, textures_[i].id);
        glUniform1i(glGetUniformLocation(program, textures_[i].sampler.c_str()), first_unit + static_cast<int>(i));
    }
    for (const auto& set : uniforms_) set(program);
}

}  // namespace fogview
