(async () => {
  const say = (text) => {
    const error = document.getElementById("error");
    error.textContent = (error.textContent ? error.textContent + " " : "") + text;
  };
  const fail = (e, what) => { say(`The ${what} could not be drawn: ${e}.`); console.error(e); };
  // plotly.js reads back from 2D canvases: say so when they are made, or Chromium warns on the console
  const getContext = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, options) {
    return getContext.call(this, kind, kind === "2d" ? { willReadFrequently: true, ...options } : options);
  };
  try {
    if (typeof DecompressionStream === "undefined")
      throw new Error("this browser cannot unpack the page's plotting library (no DecompressionStream); "
                      + "open the page in a current Chrome, Edge, Firefox or Safari");
    const unpack = async (id) => {
      const bytes = Uint8Array.from(atob(document.getElementById(id).textContent.trim()), (c) => c.charCodeAt(0));
      return await new Response(new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"))).text();
    };
    const lib = document.createElement("script");
    lib.text = await unpack("plotly-gz");
    document.head.appendChild(lib);
    const figures = JSON.parse(await unpack("figures-gz"));
    const canvas = document.createElement("canvas");
    const webgl = !!(canvas.getContext("webgl2") || canvas.getContext("webgl"));
    for (const [id, fig] of Object.entries(figures)) {
      if (id === "scene" && !webgl) {
        say("This browser has no WebGL: the 3D view cannot be drawn; the rest of the page is.");
        continue;
      }
      try {
        await Plotly.newPlot(id, fig.data, fig.layout, fig.config);
        if (fig.frames) await Plotly.addFrames(id, fig.frames);
      } catch (e) { fail(e, `figure '${id}'`); }
    }
    document.body.dataset.ready = "1";
  } catch (e) { fail(e, "figures"); }
})();
