var videoFailed = false;
function showVideoOrNote() {
  var video = document.querySelector("video"), note = document.getElementById("no-video");
  if (!video || !note) return;
  video.hidden = videoFailed;
  note.hidden = !videoFailed;
}
document.addEventListener("error", function (ev) {
  if (ev.target.tagName !== "SOURCE" && ev.target.tagName !== "VIDEO") return;
  videoFailed = true;
  showVideoOrNote();
}, true);
document.addEventListener("DOMContentLoaded", showVideoOrNote);
window.addEventListener("load", function () {
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) {
    if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
  }
  document.documentElement.setAttribute("data-images", ok + "/" + imgs.length);
});
