#include "ijpf/hal/video.h"

#include <cmath>
#include <cstdio>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libswscale/swscale.h>
}

namespace ijpf::hal {

void draw_tracking_overlay(cv::Mat* image, const CameraIntrinsics& camera, const TrackResult& track,
                           const std::vector<Eigen::Vector3d>& goal_path_C,
                           const std::vector<Eigen::Vector3d>& pom_path_C) {
  auto polyline = [&](const std::vector<Eigen::Vector3d>& path, const cv::Scalar& colour) {
    std::vector<cv::Point> px;
    for (const Eigen::Vector3d& p : path) {
      if (!(p.z() > 1e-4)) continue;
      const Eigen::Vector2d uv = camera.project(p);
      // Fixed point with 4 fractional bits: subpixel lines.
      px.emplace_back(static_cast<int>(std::lround(uv.x() * 16)), static_cast<int>(std::lround(uv.y() * 16)));
    }
    if (px.size() >= 2) cv::polylines(*image, px, false, colour, 1, cv::LINE_AA, 4);
  };
  polyline(goal_path_C, cv::Scalar(0, 0, 255));
  polyline(pom_path_C, cv::Scalar(0, 200, 0));
  if (track.has_corners) {
    std::vector<cv::Point> q;
    for (const Eigen::Vector2d& c : track.corners)
      q.emplace_back(static_cast<int>(std::lround(c.x() * 16)), static_cast<int>(std::lround(c.y() * 16)));
    const cv::Scalar colour = track.ok() ? cv::Scalar(255, 200, 0) : cv::Scalar(0, 165, 255);
    cv::polylines(*image, q, true, colour, 1, cv::LINE_AA, 4);
  }
  std::string label = std::string("tag ") + to_string(track.status);
  if (track.ok()) {
    char buf[96];
    const Eigen::Vector3d t = track.X_CP.translation() * 1e3;
    std::snprintf(buf, sizeof buf, "  POM %.2f %.2f %.2f mm", t.x(), t.y(), t.z());
    label += buf;
  }
  cv::putText(*image, label, cv::Point(8, 20), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              track.ok() ? cv::Scalar(255, 255, 255) : cv::Scalar(0, 165, 255), 1, cv::LINE_AA);
}

// The video is written through libavcodec and libavformat directly rather than OpenCV's
// VideoWriter, which runs x264 at its default preset ("medium", 24 ms a frame of 1280 x 480 on one
// core) and cannot set another in OpenCV 4.6. At "veryfast" a frame costs 8.7 ms for a file of the
// same size (BENCHMARKS.md, issue 15); the quality is x264's default CRF 23, as before.
namespace {

std::string av_error(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = {};
  av_strerror(code, buf, sizeof buf);
  return buf;
}

}  // namespace

struct VideoFile::Impl {
  std::string path, temp, codec;
  int width = 0, height = 0;
  AVFormatContext* format = nullptr;
  AVCodecContext* encoder = nullptr;
  AVStream* stream = nullptr;
  SwsContext* convert = nullptr;
  AVFrame* frame = nullptr;
  AVPacket* packet = nullptr;
  int frames = 0;
  bool open = false;
  bool created = false, finished = false;  // the temporary file, and whether it is complete

  ~Impl() {
    sws_freeContext(convert);
    av_frame_free(&frame);
    av_packet_free(&packet);
    avcodec_free_context(&encoder);
    if (format) {
      if (format->pb) avio_closep(&format->pb);
      avformat_free_context(format);
    }
    // A video that never finished (a constructor or close() that threw) is not left behind.
    if (created && !finished) std::remove(temp.c_str());
  }

  void check(int code, const char* what) const {
    if (code < 0) throw std::runtime_error(path + ": " + what + ": " + av_error(code));
  }

  // Hands the encoder one frame (nullptr flushes it) and writes every packet it has ready.
  void encode(const AVFrame* f) {
    check(avcodec_send_frame(encoder, f), "the encoder refused a frame");
    for (;;) {
      const int r = avcodec_receive_packet(encoder, packet);
      if (r == AVERROR(EAGAIN) || r == AVERROR_EOF) return;
      check(r, "the encoder failed");
      // Each frame lasts one frame period. x264 leaves the duration unset, and the MP4 muxer then
      // gives the last sample none: its edit list (which hides the B-frames' delay) ends a frame
      // early and a reader drops the last frame.
      if (packet->duration <= 0) packet->duration = 1;
      av_packet_rescale_ts(packet, encoder->time_base, stream->time_base);
      packet->stream_index = stream->index;
      check(av_interleaved_write_frame(format, packet), "could not write a packet");
    }
  }
};

VideoFile::VideoFile(const std::string& path, int width, int height, double fps)
    : impl_(std::make_unique<Impl>()) {
  if (width <= 0 || height <= 0 || width % 2 || height % 2)
    throw std::invalid_argument(path + ": video frames must have even, positive sizes; got " +
                                std::to_string(width) + " x " + std::to_string(height));
  if (!(fps > 0) || !std::isfinite(fps)) throw std::invalid_argument(path + ": video fps must be > 0");
  // x264 reports its statistics at the info level; errors only, as OpenCV's writer had it.
  static std::once_flag quiet;
  std::call_once(quiet, [] { av_log_set_level(AV_LOG_ERROR); });
  Impl& m = *impl_;
  m.path = path;
  const std::size_t slash = path.find_last_of('/');
  m.temp = path.substr(0, slash == std::string::npos ? 0 : slash + 1) + ".partial-" +
           path.substr(slash == std::string::npos ? 0 : slash + 1);
  m.width = width;
  m.height = height;
  m.check(avformat_alloc_output_context2(&m.format, nullptr, "mp4", m.temp.c_str()), "no MP4 muxer");
  // H.264 (x264) first, then MPEG-4 part 2 where libavcodec was built without x264.
  const AVCodec* codec = avcodec_find_encoder_by_name("libx264");
  m.codec = "avc1";
  if (!codec) {
    codec = avcodec_find_encoder(AV_CODEC_ID_MPEG4);
    m.codec = "mp4v";
  }
  if (!codec) throw std::runtime_error(path + ": no video encoder (neither libx264 nor mpeg4 in libavcodec)");
  m.encoder = avcodec_alloc_context3(codec);
  m.frame = av_frame_alloc();
  m.packet = av_packet_alloc();
  if (!m.encoder || !m.frame || !m.packet) throw std::bad_alloc();
  m.encoder->width = width;
  m.encoder->height = height;
  m.encoder->pix_fmt = AV_PIX_FMT_YUV420P;
  m.encoder->framerate = av_d2q(fps, 100000);
  m.encoder->time_base = av_inv_q(m.encoder->framerate);
  // One thread: the run's cores are the physics' and the renderer's; x264's frame threads would
  // also hold frames back. (0 would let libavcodec choose.)
  m.encoder->thread_count = 1;
  if (m.format->oformat->flags & AVFMT_GLOBALHEADER) m.encoder->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  AVDictionary* options = nullptr;
  if (m.codec == "avc1") {
    av_dict_set(&options, "preset", "veryfast", 0);
    av_dict_set(&options, "crf", "23", 0);
  } else {
    m.encoder->bit_rate = 4'000'000;
  }
  const int opened = avcodec_open2(m.encoder, codec, &options);
  av_dict_free(&options);
  m.check(opened, "could not open the video encoder");
  m.stream = avformat_new_stream(m.format, nullptr);
  if (!m.stream) throw std::bad_alloc();
  m.stream->time_base = m.encoder->time_base;
  m.check(avcodec_parameters_from_context(m.stream->codecpar, m.encoder), "encoder parameters");
  m.check(avio_open(&m.format->pb, m.temp.c_str(), AVIO_FLAG_WRITE), ("could not create " + m.temp).c_str());
  m.created = true;
  m.check(avformat_write_header(m.format, nullptr), "could not write the MP4 header");
  m.frame->format = AV_PIX_FMT_YUV420P;
  m.frame->width = width;
  m.frame->height = height;
  m.check(av_frame_get_buffer(m.frame, 0), "frame buffer");
  m.convert = sws_getContext(width, height, AV_PIX_FMT_BGR24, width, height, AV_PIX_FMT_YUV420P,
                             SWS_BICUBIC, nullptr, nullptr, nullptr);
  if (!m.convert) throw std::runtime_error(path + ": no BGR to YUV 4:2:0 conversion");
  m.open = true;
}

VideoFile::~VideoFile() {
  try {
    close();
  } catch (...) {
  }
}

void VideoFile::write(const cv::Mat& frame) {
  Impl& m = *impl_;
  if (!m.open) throw std::logic_error(m.path + ": video already closed");
  if (frame.cols != m.width || frame.rows != m.height || frame.type() != CV_8UC3)
    throw std::invalid_argument(m.path + ": frame must be BGR " + std::to_string(m.width) + " x " +
                                std::to_string(m.height));
  // The encoder may still hold the last frame's planes (a reference): a buffer of its own then.
  m.check(av_frame_make_writable(m.frame), "frame buffer");
  const uint8_t* src[1] = {frame.data};
  const int stride[1] = {static_cast<int>(frame.step[0])};
  sws_scale(m.convert, src, stride, 0, m.height, m.frame->data, m.frame->linesize);
  m.frame->pts = m.frames;
  m.encode(m.frame);
  ++m.frames;
}

void VideoFile::close() {
  Impl& m = *impl_;
  if (!m.open) return;
  m.open = false;
  m.encode(nullptr);
  m.check(av_write_trailer(m.format), "could not finish the MP4");
  m.check(avio_closep(&m.format->pb), "could not close the file");
  m.finished = true;
  if (std::rename(m.temp.c_str(), m.path.c_str()) != 0)
    throw std::runtime_error(m.path + ": could not rename the finished video into place");
}

int VideoFile::frames() const { return impl_->frames; }
const std::string& VideoFile::codec() const { return impl_->codec; }

}  // namespace ijpf::hal
