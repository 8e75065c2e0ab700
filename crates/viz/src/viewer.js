// gagrasp viewer: draws the embedded object and posed hand links with WebGL, or with a canvas-2D
// painter's algorithm where WebGL is unavailable. Everything it needs is in #gagrasp-data.
(function () {
  'use strict';

  var statusLine = document.getElementById('status');

  function fail(err) {
    document.body.setAttribute('data-renderer', 'error');
    statusLine.textContent = 'viewer error: ' + (err && err.message ? err.message : String(err));
  }

  // ---- small vector and matrix helpers (matrices column-major, as WebGL wants them) ----
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function add(a, b) { return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]; }
  function scale(a, s) { return [a[0] * s, a[1] * s, a[2] * s]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) {
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  }
  function normalize(a) { var n = Math.sqrt(dot(a, a)); return n > 0 ? scale(a, 1 / n) : [0, 0, 0]; }

  function multiply(a, b) {
    var out = new Float32Array(16);
    for (var c = 0; c < 4; c++) {
      for (var r = 0; r < 4; r++) {
        var s = 0;
        for (var k = 0; k < 4; k++) { s += a[k * 4 + r] * b[c * 4 + k]; }
        out[c * 4 + r] = s;
      }
    }
    return out;
  }

  function perspective(fovY, aspect, near, far) {
    var f = 1 / Math.tan(fovY / 2);
    var m = new Float32Array(16);
    m[0] = f / aspect; m[5] = f; m[10] = (far + near) / (near - far); m[11] = -1;
    m[14] = 2 * far * near / (near - far);
    return m;
  }

  // world -> eye coordinates (OpenGL convention: the camera looks down -z)
  function viewMatrix(cam) {
    var r = cam.right, u = cam.up, f = cam.forward, e = cam.eye;
    var m = new Float32Array(16);
    m[0] = r[0]; m[4] = r[1]; m[8] = r[2]; m[12] = -dot(r, e);
    m[1] = u[0]; m[5] = u[1]; m[9] = u[2]; m[13] = -dot(u, e);
    m[2] = -f[0]; m[6] = -f[1]; m[10] = -f[2]; m[14] = dot(f, e);
    m[15] = 1;
    return m;
  }

  // a 12-number pose (rotation row by row, translation) as a column-major 4x4 matrix
  function poseMatrix(p) {
    var m = new Float32Array(16);
    m[0] = p[0]; m[4] = p[1]; m[8] = p[2]; m[12] = p[9];
    m[1] = p[3]; m[5] = p[4]; m[9] = p[5]; m[13] = p[10];
    m[2] = p[6]; m[6] = p[7]; m[10] = p[8]; m[14] = p[11];
    m[15] = 1;
    return m;
  }
  var IDENTITY_POSE = [1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0];

  function applyPose(p, v) {
    return [p[0] * v[0] + p[1] * v[1] + p[2] * v[2] + p[9],
            p[3] * v[0] + p[4] * v[1] + p[5] * v[2] + p[10],
            p[6] * v[0] + p[7] * v[1] + p[8] * v[2] + p[11]];
  }

  // ---- geometry: decode quantised meshes, expand to flat-shaded triangle lists ----
  function decodeMesh(q) {
    var n = q.positions.length / 3, t = q.triangles.length / 3;
    var pos = new Float32Array(q.positions.length);
    for (var i = 0; i < q.positions.length; i++) {
      pos[i] = q.origin[i % 3] + q.step * q.positions[i];
    }
    var flat = new Float32Array(t * 9), normals = new Float32Array(t * 9), faceNormals = new Float32Array(t * 3);
    for (var j = 0; j < t; j++) {
      var ia = q.triangles[3 * j], ib = q.triangles[3 * j + 1], ic = q.triangles[3 * j + 2];
      if (ia >= n || ib >= n || ic >= n) { throw new Error('mesh ' + q.name + ': triangle ' + j + ' out of range'); }
      var a = [pos[3 * ia], pos[3 * ia + 1], pos[3 * ia + 2]];
      var b = [pos[3 * ib], pos[3 * ib + 1], pos[3 * ib + 2]];
      var c = [pos[3 * ic], pos[3 * ic + 1], pos[3 * ic + 2]];
      var nrm = normalize(cross(sub(b, a), sub(c, a)));
      var corners = [a, b, c];
      for (var k = 0; k < 3; k++) {
        for (var d = 0; d < 3; d++) {
          flat[9 * j + 3 * k + d] = corners[k][d];
          normals[9 * j + 3 * k + d] = nrm[d];
        }
      }
      faceNormals[3 * j] = nrm[0]; faceNormals[3 * j + 1] = nrm[1]; faceNormals[3 * j + 2] = nrm[2];
    }
    return { name: q.name, colour: q.colour, triangles: t, flat: flat, normals: normals, faceNormals: faceNormals };
  }

  // ---- camera: orbit around the view's target at its distance (framed in Rust for viewAspect) ----
  function makeCamera(view, azimuthDeg, elevationDeg, zoom, fovYDeg, aspect, viewAspect) {
    var az = azimuthDeg * Math.PI / 180, el = elevationDeg * Math.PI / 180;
    var dir = [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)];
    var forward = scale(dir, -1);
    var worldUp = Math.abs(dir[2]) > 0.999 ? [0, 1, 0] : [0, 0, 1];
    var right = normalize(cross(forward, worldUp));
    var up = cross(right, forward);
    // a window narrower than the framing's aspect steps back so the width still fits
    var distance = view.distance * zoom * Math.max(1, viewAspect / aspect);
    var eye = add(view.target, scale(dir, distance));
    // the light comes from behind the viewer, above and to the left (as in the PNG renderer)
    var light = normalize(add(add(scale(forward, -1), scale(up, 0.55)), scale(right, -0.35)));
    return { eye: eye, right: right, up: up, forward: forward, fovY: fovYDeg * Math.PI / 180,
             // the arm may reach far beyond the framed points: keep a generous depth range
             near: Math.max(0.002, distance * 0.02), far: distance + 2, light: light };
  }

  // ---- WebGL renderer ----
  var VERTEX_SHADER = [
    'attribute vec3 aPosition;', 'attribute vec3 aNormal;',
    'uniform mat4 uViewProjection;', 'uniform mat4 uModel;', 'uniform mat3 uRotation;',
    'varying vec3 vNormal;',
    'void main() {',
    '  vNormal = uRotation * aNormal;',
    '  gl_Position = uViewProjection * uModel * vec4(aPosition, 1.0);',
    '}'].join('\n');
  var FRAGMENT_SHADER = [
    'precision mediump float;',
    'uniform vec3 uColour;', 'uniform vec3 uLight;', 'uniform float uAmbient;',
    'varying vec3 vNormal;',
    'void main() {',
    '  float d = min(abs(dot(normalize(vNormal), uLight)), 1.0);',
    '  gl_FragColor = vec4(uColour * (uAmbient + (1.0 - uAmbient) * d), 1.0);',
    '}'].join('\n');

  function webglRenderer(canvas, meshes, ambient) {
    var gl = null;
    try {
      var opts = { antialias: true, preserveDrawingBuffer: true };
      gl = canvas.getContext('webgl', opts) || canvas.getContext('experimental-webgl', opts);
    } catch (e) { gl = null; }
    if (!gl) { return null; }
    function shader(type, source) {
      var s = gl.createShader(type);
      gl.shaderSource(s, source);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) { throw new Error(gl.getShaderInfoLog(s)); }
      return s;
    }
    var program;
    try {
      program = gl.createProgram();
      gl.attachShader(program, shader(gl.VERTEX_SHADER, VERTEX_SHADER));
      gl.attachShader(program, shader(gl.FRAGMENT_SHADER, FRAGMENT_SHADER));
      gl.linkProgram(program);
      if (!gl.getProgramParameter(program, gl.LINK_STATUS)) { return null; }
    } catch (e) { return null; }
    var loc = {
      position: gl.getAttribLocation(program, 'aPosition'),
      normal: gl.getAttribLocation(program, 'aNormal'),
      viewProjection: gl.getUniformLocation(program, 'uViewProjection'),
      model: gl.getUniformLocation(program, 'uModel'),
      rotation: gl.getUniformLocation(program, 'uRotation'),
      colour: gl.getUniformLocation(program, 'uColour'),
      light: gl.getUniformLocation(program, 'uLight'),
      ambient: gl.getUniformLocation(program, 'uAmbient')
    };
    var buffers = meshes.map(function (m) {
      var p = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, p);
      gl.bufferData(gl.ARRAY_BUFFER, m.flat, gl.STATIC_DRAW);
      var n = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, n);
      gl.bufferData(gl.ARRAY_BUFFER, m.normals, gl.STATIC_DRAW);
      return { position: p, normal: n, count: m.triangles * 3 };
    });
    return {
      kind: 'webgl',
      draw: function (frame) {
        gl.viewport(0, 0, canvas.width, canvas.height);
        var bg = frame.background;
        gl.clearColor(bg[0] / 255, bg[1] / 255, bg[2] / 255, 1);
        gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
        gl.enable(gl.DEPTH_TEST);
        gl.useProgram(program);
        var cam = frame.camera;
        var vp = multiply(perspective(cam.fovY, canvas.width / canvas.height, cam.near, cam.far), viewMatrix(cam));
        gl.uniformMatrix4fv(loc.viewProjection, false, vp);
        gl.uniform3fv(loc.light, new Float32Array(cam.light));
        gl.uniform1f(loc.ambient, ambient);
        frame.items.forEach(function (item) {
          var b = buffers[item.mesh], p = item.pose, c = meshes[item.mesh].colour;
          gl.uniformMatrix4fv(loc.model, false, poseMatrix(p));
          gl.uniformMatrix3fv(loc.rotation, false, new Float32Array([p[0], p[3], p[6], p[1], p[4], p[7], p[2], p[5], p[8]]));
          gl.uniform3fv(loc.colour, new Float32Array([c[0] / 255, c[1] / 255, c[2] / 255]));
          gl.bindBuffer(gl.ARRAY_BUFFER, b.position);
          gl.enableVertexAttribArray(loc.position);
          gl.vertexAttribPointer(loc.position, 3, gl.FLOAT, false, 0, 0);
          gl.bindBuffer(gl.ARRAY_BUFFER, b.normal);
          gl.enableVertexAttribArray(loc.normal);
          gl.vertexAttribPointer(loc.normal, 3, gl.FLOAT, false, 0, 0);
          gl.drawArrays(gl.TRIANGLES, 0, b.count);
        });
      }
    };
  }

  // ---- canvas-2D fallback: project every triangle, sort far to near, fill ----
  function canvasRenderer(canvas, meshes, ambient) {
    var ctx = canvas.getContext('2d');
    if (!ctx) { return null; }
    return {
      kind: 'canvas2d',
      draw: function (frame) {
        var w = canvas.width, h = canvas.height, cam = frame.camera;
        var focal = h / 2 / Math.tan(cam.fovY / 2);
        var bg = frame.background;
        ctx.fillStyle = 'rgb(' + bg[0] + ',' + bg[1] + ',' + bg[2] + ')';
        ctx.fillRect(0, 0, w, h);
        var total = 0;
        frame.items.forEach(function (item) { total += meshes[item.mesh].triangles; });
        var xs = new Float32Array(total * 3), ys = new Float32Array(total * 3);
        var depth = new Float32Array(total), colour = new Array(total), order = [];
        var t = 0;
        frame.items.forEach(function (item) {
          var m = meshes[item.mesh], p = item.pose;
          for (var j = 0; j < m.triangles; j++, t++) {
            var visible = true, zsum = 0;
            for (var k = 0; k < 3; k++) {
              var o = 9 * j + 3 * k;
              var v = applyPose(p, [m.flat[o], m.flat[o + 1], m.flat[o + 2]]);
              var d = sub(v, cam.eye);
              var z = dot(d, cam.forward);
              if (z <= cam.near * 0.5) { visible = false; break; }
              xs[3 * t + k] = w / 2 + focal * dot(d, cam.right) / z;
              ys[3 * t + k] = h / 2 - focal * dot(d, cam.up) / z;
              zsum += z;
            }
            if (!visible) { continue; }
            var fn = [m.faceNormals[3 * j], m.faceNormals[3 * j + 1], m.faceNormals[3 * j + 2]];
            var n = [p[0] * fn[0] + p[1] * fn[1] + p[2] * fn[2],
                     p[3] * fn[0] + p[4] * fn[1] + p[5] * fn[2],
                     p[6] * fn[0] + p[7] * fn[1] + p[8] * fn[2]];
            var s = ambient + (1 - ambient) * Math.min(Math.abs(dot(n, cam.light)), 1);
            colour[t] = 'rgb(' + Math.round(m.colour[0] * s) + ',' + Math.round(m.colour[1] * s) + ',' + Math.round(m.colour[2] * s) + ')';
            depth[t] = zsum / 3;
            order.push(t);
          }
        });
        order.sort(function (a, b) { return depth[b] - depth[a]; });
        ctx.lineJoin = 'round';
        ctx.lineWidth = 0.75;
        for (var i = 0; i < order.length; i++) {
          var q = order[i];
          ctx.beginPath();
          ctx.moveTo(xs[3 * q], ys[3 * q]);
          ctx.lineTo(xs[3 * q + 1], ys[3 * q + 1]);
          ctx.lineTo(xs[3 * q + 2], ys[3 * q + 2]);
          ctx.closePath();
          ctx.fillStyle = colour[q];
          ctx.strokeStyle = colour[q];
          ctx.fill();
          ctx.stroke();
        }
      }
    };
  }

  function main() {
    var data = JSON.parse(document.getElementById('gagrasp-data').textContent);
    if (data.format !== 'gagrasp-viewer/1') { throw new Error('unknown data format ' + data.format); }
    var meshes = [decodeMesh(data.object)].concat(data.hand.map(decodeMesh));
    var background = [246, 247, 249];
    var canvas = document.getElementById('view');
    // '#canvas2d' at the end of the address selects the fallback renderer (for comparison and tests)
    var wantWebgl = window.location.hash !== '#canvas2d';
    var renderer = (wantWebgl && webglRenderer(canvas, meshes, data.ambient)) || canvasRenderer(canvas, meshes, data.ambient);
    if (!renderer) { throw new Error('this browser offers neither WebGL nor canvas 2D'); }
    document.body.setAttribute('data-renderer', renderer.kind);
    function css(c) { return 'rgb(' + c[0] + ',' + c[1] + ',' + c[2] + ')'; }
    document.getElementById('swatch-object').style.background = css(data.object.colour);
    if (data.hand.length > 0) { document.getElementById('swatch-hand').style.background = css(data.hand[0].colour); }

    var pick = document.getElementById('pick');
    var info = document.getElementById('info');
    var grasps = data.grasps;
    grasps.forEach(function (g, i) {
      var opt = document.createElement('option');
      opt.value = String(i);
      var verdict = g.info && g.info.success === true ? ' \u2713' : (g.info && g.info.success === false ? ' \u2717' : '');
      opt.textContent = 'grasp ' + g.index + verdict;
      pick.appendChild(opt);
    });
    var state = { current: 0, azimuth: 0, elevation: 20, zoom: 1 };
    function currentView() {
      var g = grasps[state.current];
      return g ? g.camera : data.object_camera;
    }
    function resetView() {
      var v = currentView();
      state.azimuth = v.view[0];
      state.elevation = v.view[1];
      state.zoom = 1;
    }

    function describe(g) {
      info.textContent = '';
      if (!g) { info.textContent = 'no grasps: the object alone'; return; }
      var head = document.createElement('span');
      head.textContent = (state.current + 1) + ' / ' + grasps.length + '  ';
      info.appendChild(head);
      var badge = document.createElement('span');
      var i = g.info;
      if (i && i.success === true) { badge.className = 'badge ok'; badge.textContent = 'success'; }
      else if (i && i.success === false) { badge.className = 'badge fail'; badge.textContent = 'failure'; }
      else { badge.className = 'badge unknown'; badge.textContent = 'not evaluated'; }
      info.appendChild(badge);
      var parts = [];
      if (i && typeof i.penetration_mm === 'number') { parts.push('penetration ' + i.penetration_mm.toFixed(2) + ' mm'); }
      if (i && typeof i.contacts === 'number') { parts.push(i.contacts + ' contacts'); }
      if (i && i.error) { parts.push('error: ' + i.error); }
      if (parts.length) {
        var rest = document.createElement('span');
        rest.textContent = '  ' + parts.join(' \u00b7 ');
        info.appendChild(rest);
      }
    }

    var pending = false;
    function draw() {
      pending = false;
      var dpr = window.devicePixelRatio || 1;
      var w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
      if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
      var g = grasps[state.current];
      var camera = makeCamera(currentView(), state.azimuth, state.elevation, state.zoom, data.fov_y_deg, w / h,
                              data.viewer_aspect);
      var items = [{ mesh: 0, pose: IDENTITY_POSE }];
      if (g) {
        for (var l = 0; l < data.hand.length; l++) { items.push({ mesh: l + 1, pose: g.poses[l] }); }
      }
      renderer.draw({ camera: camera, items: items, background: background });
    }
    function redraw() {
      if (!pending) { pending = true; window.requestAnimationFrame(draw); }
    }
    function select(i) {
      if (grasps.length === 0) { return; }
      state.current = (i + grasps.length) % grasps.length;
      pick.value = String(state.current);
      resetView();
      describe(grasps[state.current]);
      redraw();
    }

    pick.addEventListener('change', function () { select(parseInt(pick.value, 10)); });
    document.getElementById('prev').addEventListener('click', function () { select(state.current - 1); });
    document.getElementById('next').addEventListener('click', function () { select(state.current + 1); });
    if (grasps.length === 0) {
      pick.disabled = true;
      document.getElementById('prev').disabled = true;
      document.getElementById('next').disabled = true;
    }
    document.addEventListener('keydown', function (e) {
      if (e.target === pick) { return; }
      if (e.key === 'ArrowLeft' || e.key === 'PageUp') { select(state.current - 1); e.preventDefault(); }
      else if (e.key === 'ArrowRight' || e.key === 'PageDown') { select(state.current + 1); e.preventDefault(); }
      else if (e.key === 'r' || e.key === 'R') { resetView(); redraw(); }
      else if (e.key === '+' || e.key === '=') { state.zoom = Math.max(0.2, state.zoom / 1.15); redraw(); }
      else if (e.key === '-' || e.key === '_') { state.zoom = Math.min(6, state.zoom * 1.15); redraw(); }
    });
    var drag = null;
    canvas.addEventListener('pointerdown', function (e) {
      drag = { x: e.clientX, y: e.clientY };
      canvas.setPointerCapture(e.pointerId);
      canvas.style.cursor = 'grabbing';
    });
    canvas.addEventListener('pointermove', function (e) {
      if (!drag) { return; }
      state.azimuth -= (e.clientX - drag.x) * 0.4;
      state.elevation = Math.max(-89, Math.min(89, state.elevation + (e.clientY - drag.y) * 0.4));
      drag = { x: e.clientX, y: e.clientY };
      redraw();
    });
    function endDrag() { drag = null; canvas.style.cursor = 'grab'; }
    canvas.addEventListener('pointerup', endDrag);
    canvas.addEventListener('pointercancel', endDrag);
    canvas.addEventListener('wheel', function (e) {
      e.preventDefault();
      state.zoom = Math.max(0.2, Math.min(6, state.zoom * Math.exp(e.deltaY * 0.001)));
      redraw();
    }, { passive: false });
    window.addEventListener('resize', redraw);

    resetView();
    describe(grasps[0]);
    statusLine.textContent = renderer.kind + ' \u00b7 ' + data.hand_name + ' \u00b7 ' + grasps.length + ' grasps';
    draw();
  }

  try { main(); } catch (e) { fail(e); }
})();
