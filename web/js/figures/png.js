// A figure as a PNG for download: white background, the caption as on screen (its note too), the
// runs it draws, the canvas, and the legend, each wrapped to the chart's width.

//! The chart `u` of `panel` as a PNG data URL; `runsLabel` names the runs it draws.
export function figurePng(u, panel, runsLabel) {
  const canvas = u.ctx.canvas;
  const dpr = canvas.width / u.width;
  const caption = panel.querySelector('figcaption')?.cloneNode(true);
  const note = [...(caption?.querySelectorAll('.dim') ?? [])].map((n) => n.textContent.trim()).filter(Boolean).join(' ');
  caption?.querySelectorAll('.dim').forEach((n) => n.remove());
  const measure = document.createElement('canvas').getContext('2d');
  const titleFont = `600 ${13 * dpr}px system-ui, sans-serif`;
  measure.font = titleFont;
  // The title names the runs; when that is wider than the chart, the runs go on a second line.
  const caption1 = caption?.textContent.trim() ?? '';
  const oneLine = `${caption1}${runsLabel ? ` — ${runsLabel}` : ''}`;
  const titleLines = measure.measureText(oneLine).width <= canvas.width - 16 * dpr || !runsLabel ? [oneLine] : [caption1, runsLabel];
  // The caption's note, wrapped to the width, in the legend's font.
  measure.font = `${12 * dpr}px system-ui, sans-serif`;
  const noteLines = [];
  for (const word of note.split(/\s+/).filter(Boolean)) {
    const last = noteLines.length ? noteLines[noteLines.length - 1] : null;
    if (last !== null && measure.measureText(`${last} ${word}`).width <= canvas.width - 16 * dpr) noteLines[noteLines.length - 1] = `${last} ${word}`;
    else noteLines.push(word);
  }
  // Lay the legend entries out in rows that fit the canvas width.
  const entries = [];
  let x = 8 * dpr, row = 0;
  u.series.forEach((s, i) => {
    if (i === 0 || !s.label || !s.show) return;
    const w = 22 * dpr + measure.measureText(s.label).width + 14 * dpr;
    if (x + w > canvas.width && x > 8 * dpr) { row++; x = 8 * dpr; }
    entries.push({ s, i, x, row });
    x += w;
  });
  const rowH = 18 * dpr, titleH = (8 + 18 * titleLines.length + 16 * noteLines.length) * dpr;
  const legendH = (row + 1) * rowH + 6 * dpr;
  const out = document.createElement('canvas');
  out.width = canvas.width;
  out.height = canvas.height + titleH + legendH;
  const g = out.getContext('2d');
  g.fillStyle = '#fff';
  g.fillRect(0, 0, out.width, out.height);
  g.fillStyle = '#1d2330';
  g.font = titleFont;
  titleLines.forEach((line, i) => g.fillText(line, 8 * dpr, (18 + 18 * i) * dpr));
  g.font = `${12 * dpr}px system-ui, sans-serif`;
  g.fillStyle = '#4b5563';
  noteLines.forEach((line, i) => g.fillText(line, 8 * dpr, (18 + 18 * titleLines.length + 16 * i) * dpr));
  g.drawImage(canvas, 0, titleH);
  g.font = `${12 * dpr}px system-ui, sans-serif`;
  for (const { s, i, x: ex, row: r } of entries) {
    const y = titleH + canvas.height + 14 * dpr + r * rowH;
    const stroke = typeof s.stroke === 'function' ? s.stroke(u, i) : s.stroke;
    g.strokeStyle = stroke;
    g.lineWidth = 2 * dpr;
    g.setLineDash((s.dash ?? []).map((v) => v * dpr));
    g.beginPath(); g.moveTo(ex, y - 4 * dpr); g.lineTo(ex + 18 * dpr, y - 4 * dpr); g.stroke();
    g.setLineDash([]);
    g.fillStyle = '#1d2330';
    g.fillText(s.label, ex + 22 * dpr, y);
  }
  return out.toDataURL('image/png');
}
